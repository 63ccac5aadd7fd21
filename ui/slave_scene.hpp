#pragma once
// The slave view's scene: base and top plates, the four UPS legs, the needle guide and the needle,
// the phantom (skin, gelatin, target ellipsoid), the entry point (RCM), the planned line from the
// entry to the target, the tip's trajectory so far and the tip-to-target distance; the needle's
// current line extended (dashed) to the target's depth, to compare with the plan; a legend of the
// colours. Before every render the 2D overlays are laid out for the view's size (font sizes, the
// leg labels pushed apart on screen so that none overlaps another).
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
class vtkObject;
class vtkTextActor;

namespace ns {
struct SlavePose;
}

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
    /// Overlay texts shown so far (grows when update() changed a drawn text).
    std::uint64_t textsShown() const { return textRefresh_.shownCount(); }
    std::string overlayText() const;
    /// The overlay text the view shows now (overlayText() up to TextRefresh::kInterval late).
    std::string shownOverlayText() const;
    /// Colour of the target ellipsoid (RGB 0..1), so a test can look for it in a picture.
    static Vec3 targetColour();
    /// Colour of the needle's extension line (RGB 0..1).
    static Vec3 extensionColour();

    /// One row of the legend: the colour and what it means.
    struct LegendEntry {
        Vec3 colour;
        std::string text;
    };
    static std::vector<LegendEntry> legend();
    /// The extension line: shown, and its ends (mm, base frame; from the tip to the target depth).
    bool extensionVisible() const;
    Vec3 extensionStart() const { return extensionStart_; }
    Vec3 extensionEnd() const { return extensionEnd_; }
    /// The 2D overlays, for the tests' screen-rectangle checks (vtkTextActor::GetBoundingBox).
    vtkTextActor* infoActor() const;
    std::array<vtkTextActor*, 4> legLabelActors() const;
    std::vector<vtkTextActor*> legendActors() const;
    /// The close-up's viewport (normalised x0, y0, x1, y1).
    static constexpr std::array<double, 4> kCloseUpViewport{0.75, 0.0, 1.0, 0.30};

private:
    void buildStatic();
    /// The robot: base and top plates, needle guide, legs, needle, tip and carriage.
    void addRobotActors();
    /// The planned line (rebuilt by setPlannedLine) and the planned target.
    void addPlanActors();
    void addTrailActor();
    /// update()'s parts: the legs and their labels' texts (true when a label changed), the needle
    /// (returns its tip, mm), the plan, trajectory and extension line, the overlay text, and the
    /// texts handed to VTK at the refresh interval.
    bool moveLegs(const SlaveViewState& state, const SlavePose& pose);
    Vec3 moveNeedle(const SlaveViewState& state, const SlavePose& pose, const Mat3& r);
    void updatePlanAndTrail(const SlaveViewState& state, const Vec3& tipMm, const Vec3& axis);
    void writeOverlayText(const SlaveViewState& state, const Vec3& tipMm, const Vec3& axis);
    void refreshTexts(bool labelChanged);
    void aimCloseUp();
    void setPlannedLine(const Vec3& entryMm, const Vec3& targetMm, bool visible);
    void appendTrail(const Vec3& tipMm);
    void flushTrail();
    void buildOverlays();
    void buildExtension();
    void setExtension(const Vec3& tipMm, const Vec3& endMm, bool visible);
    /// Before each render of the main view: font sizes for its width, leg labels apart on screen.
    void onRenderStart(vtkObject*, unsigned long, void*);
    void layoutLegLabels();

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
    std::array<vtkSmartPointer<vtkTextActor>, 4> legLabels_{}; ///< at display points (2D overlay)
    std::array<Vec3, 4> legAnchors_{};                         ///< mm, where each label belongs
    vtkSmartPointer<vtkActor> extension_;
    vtkSmartPointer<vtkPoints> extensionPoints_;
    vtkSmartPointer<vtkPolyData> extensionData_;
    Vec3 extensionStart_ = Vec3::Zero(), extensionEnd_ = Vec3::Zero();
    std::vector<vtkSmartPointer<vtkTextActor>> legendTexts_;
    std::vector<vtkSmartPointer<vtkTextActor>> legendSwatches_;
    unsigned long renderObserver_ = 0;
    int laidOutWidth_ = -1; ///< px width the font sizes were chosen for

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
