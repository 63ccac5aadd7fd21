#pragma once
// The master view's scene: the spherical parallel master with its four chains, the top platform
// and the insertion handle. Each chain's links are arcs about the common centre O between its
// joint axes S1 -> S2 -> S3, with the axes from the chain rotations of design/KINEMATICS.md:
//   S1 = Rz(g01) Rx(a01) z,   S2 = Rz(g01) Rx(a01) Rz(psi1) Rx(a12) z,  psi1 = phi1 + 90 deg,
//   S3 = R_o Rz(g34) Rx(a34) z,   S4 = R_o z.
// Links are rigid: each is built once and only its actor's matrix changes per frame. Colours
// show the handle state (free, held, at a limit). Scene units: mm.
#include "core/kinematics/master_geometry.hpp"
#include "ui/scene_geometry.hpp"
#include "ui/view_state.hpp"

#include <array>
#include <string>
#include <vtkSmartPointer.h>

class vtkActor;
class vtkObject;
class vtkRenderer;
class vtkTextActor;

namespace ns::ui {

/// The joint axes of one chain (unit vectors, base frame) for a platform pose and joint angle.
struct MasterChainAxes {
    Vec3 s1, s2, s3, s4;
};
MasterChainAxes masterChainAxes(const MasterChainGeometry& chain, const Mat3& platform, double phi1);

class MasterScene {
public:
    explicit MasterScene(const MasterGeometry& geometry);
    ~MasterScene();
    MasterScene(const MasterScene&) = delete;
    MasterScene& operator=(const MasterScene&) = delete;

    vtkRenderer* renderer() const;
    void update(const MasterViewState& state);
    void resetCamera();
    /// Antialiasing (FXAA); off by default (see SlaveScene::setSmoothEdges).
    void setSmoothEdges(bool on);

    std::string overlayText() const;
    /// A changed overlay text waits for the text refresh interval: update() again.
    bool textPending() const { return textRefresh_.pending(); }
    /// Overlay texts shown so far (grows when update() changed the drawn text).
    std::uint64_t textsShown() const { return textRefresh_.shownCount(); }
    /// Colour of the platform and handle for a state (RGB 0..1), for tests.
    static Vec3 stateColour(MasterHandleState state);

    static constexpr double kProximalRadius = 88.0;  ///< mm, arcs of the links S1 -> S2
    static constexpr double kDistalRadius = 104.0;   ///< mm, arcs of the links S2 -> S3
    static constexpr double kPlatformRadius = 122.0; ///< mm, where S3 meets the platform

    /// The overlay text's actor (tests: its screen rectangle) and the rack's (handle shaft's) ends, mm.
    vtkTextActor* infoActor() const;
    std::array<Vec3, 2> shaftEnds() const { return shaftEnds_; }

private:
    void buildStatic();
    /// The platform (plate and its joints), the handle's rack and the handle.
    void addPlatformActors();
    /// Before each render: the overlay's font size for the view's width.
    void onRenderStart(vtkObject*, unsigned long, void*);

    MasterGeometry geometry_;
    vtkSmartPointer<vtkRenderer> renderer_;
    std::array<vtkSmartPointer<vtkActor>, 4> proximal_{};
    std::array<vtkSmartPointer<vtkActor>, 4> distal_{};
    vtkSmartPointer<vtkActor> platform_;
    vtkSmartPointer<vtkActor> rack_;
    vtkSmartPointer<vtkActor> handle_;
    vtkSmartPointer<vtkTextActor> info_;
    vtkSmartPointer<vtkTextActor> warning_;
    double rackBase_ = 0; ///< mm along S4 where the handle's travel starts
    double rackTop_ = 0;  ///< mm along S4 where the rack ends
    std::array<Vec3, 2> shaftEnds_{};
    unsigned long renderObserver_ = 0;
    int laidOutWidth_ = -1;
    MasterHandleState shownState_ = MasterHandleState::Free;
    bool stateShown_ = false;

    std::string fmtInfo_, nameFree_, nameHeld_, nameLimit_, textEncoder_;
    char infoBuffer_[256] = {}; ///< the newest overlay text (the actor may show it up to 100 ms late)
    scene::TextRefresh textRefresh_;
};

} // namespace ns::ui
