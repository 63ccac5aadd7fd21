#pragma once
// The slave view's scene: base and top plates, the four UPS legs, the needle guide and the needle,
// the phantom (skin, gelatin, target ellipsoid), the entry point (RCM), the planned line from the
// entry to the target, the tip's trajectory so far and the tip-to-target distance.
// Built once from the geometry; update() at display rate only moves actors, rewrites a fixed
// vtkPoints ring and changes texts (no allocation of ours per frame). Scene units: mm.
#include "core/kinematics/slave_geometry.hpp"
#include "ui/phantom_geometry.hpp"
#include "ui/scene_geometry.hpp"
#include "ui/view_state.hpp"

#include <array>
#include <string>
#include <vector>
#include <vtkSmartPointer.h>

class vtkActor;
class vtkPoints;
class vtkPolyData;
class vtkRenderer;
class vtkTextActor;

namespace ns::ui {

class SlaveScene {
public:
    static constexpr int kTrailCapacity = 4000;      ///< tip trajectory points kept (oldest dropped)
    static constexpr double kTrailSpacing = 0.25e-3; ///< m, a new point once the tip moved this far

    SlaveScene(const SlaveGeometry& geometry, const PhantomGeometry& phantom);
    ~SlaveScene();
    SlaveScene(const SlaveScene&) = delete;
    SlaveScene& operator=(const SlaveScene&) = delete;

    /// The main view's renderer, and a close-up of the phantom along the plan drawn over the main
    /// view's lower right corner (same actors, its own camera). Add both to the view.
    vtkRenderer* renderer() const;
    vtkRenderer* closeUpRenderer() const;

    /// Moves everything to the state; appends the tip to the trajectory if it moved.
    void update(const SlaveViewState& state);
    /// Adds a tip position (m, base frame) to the trajectory, e.g. from every 1 kHz sample; points
    /// closer than kTrailSpacing to the newest are skipped. Drawn at the next update().
    void appendTrajectory(const Vec3& tip);
    /// Forgets the drawn trajectory.
    void clearTrajectory();
    /// Antialiasing (FXAA) of the main view and the close-up: off by default, as with software
    /// OpenGL it costs about a third of the frame.
    void setSmoothEdges(bool on);
    /// Puts the camera back to the default framing.
    void resetCamera();

    /// For tests and reports: points currently in the trajectory, the overlay text.
    int trajectorySize() const { return trailCount_; }
    /// Trajectory points were appended since the last update().
    bool trajectoryPending() const { return trailDirty_; }
    /// A changed text (overlay, leg lengths) waits for the text refresh interval: update() again.
    bool textPending() const { return textRefresh_.pending(); }
    std::string overlayText() const;
    /// The overlay text the view shows now (overlayText() up to TextRefresh::kInterval late).
    std::string shownOverlayText() const;
    /// Colour of the target ellipsoid (RGB 0..1), so a test can look for it in a picture.
    static Vec3 targetColour();

private:
    void buildStatic();
    void aimCloseUp();
    void setPlannedLine(const Vec3& entryMm, const Vec3& targetMm, bool visible);
    void appendTrail(const Vec3& tipMm);
    void flushTrail();

    SlaveGeometry geometry_;
    PhantomGeometry phantom_;
    vtkSmartPointer<vtkRenderer> renderer_;
    vtkSmartPointer<vtkRenderer> closeUp_;

    vtkSmartPointer<vtkActor> topPlate_;
    std::array<vtkSmartPointer<vtkActor>, 4> barrels_{};
    std::array<vtkSmartPointer<vtkActor>, 4> rods_{};
    vtkSmartPointer<vtkActor> lowerGuide_;
    vtkSmartPointer<vtkActor> needle_;
    vtkSmartPointer<vtkActor> tip_;
    vtkSmartPointer<vtkActor> carriage_;
    vtkSmartPointer<vtkActor> target_;
    vtkSmartPointer<vtkActor> plannedTarget_;
    vtkSmartPointer<vtkActor> plannedLine_;
    vtkSmartPointer<vtkPolyData> plannedLineData_;
    vtkSmartPointer<vtkActor> trail_;
    vtkSmartPointer<vtkPoints> trailPoints_;
    vtkSmartPointer<vtkPolyData> trailData_;
    vtkSmartPointer<vtkTextActor> info_;
    std::array<vtkSmartPointer<vtkTextActor>, 4> legLabels_{}; ///< at world points (2D overlay)

    std::vector<Vec3> trailRing_; ///< mm, capacity kTrailCapacity
    int trailHead_ = 0;           ///< index of the oldest point
    int trailCount_ = 0;
    bool trailDirty_ = false;
    std::uint32_t trailEpoch_ = 0;
    bool haveEpoch_ = false;
    Vec3 plannedTargetMm_ = Vec3::Constant(1e9);
    bool plannedVisible_ = false;

    // Translated formats, fetched once (no string building per frame).
    std::string fmtDistance_, fmtNoTarget_, fmtDepth_, fmtTilt_, fmtLeg_;
    char infoBuffer_[512] = {}; ///< the newest overlay text (the actor may show it up to 100 ms late)
    scene::TextRefresh textRefresh_;
    std::array<std::array<char, 48>, 4> legBuffers_{};
};

} // namespace ns::ui
