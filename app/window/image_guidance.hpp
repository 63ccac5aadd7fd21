#pragma once
// The console's image guidance (issue 12), composed with the window: the "Images" dock (the six
// image views, ui/image_views_panel) fed at display rate with the needle and the plan of the
// slave's view state, its "Load images…" (a file or a DICOM series folder through
// core/imaging's readVolume: an error names the file and the reason, and the views keep what they
// showed, nothing half-loaded) and, on the simulated rig, "Phantom CT" (the rig's own phantom
// imaged by sim::makePhantomCt). The target picked on a patient's plane feeds the procedure's
// target path (MainWindow::setTargetRequested, as the typed millimetres do), mapped into the robot
// frame through the registration; a volume without a registration cannot plan. The slave's 3D view
// shows the registered volume's box and the three patient's slices (ui/volume_outline).
//
// The registration: beside the views, app/window/fiducial_registration lists the beads the
// detector finds in the shown image; registered there (needle-tip touches, or on the simulated
// rig the phantom's configured beads), its transform replaces the image's (setImages). A loaded
// file is unregistered until then; the phantom's CT starts registered by the phantom's known
// placement (sim::phantomRobotToImage()), and a measured registration replaces that.
//
// The critical structure is the vessel segmented from the shown image (planning::segmentVessel,
// once per volume), in the robot frame through the registration: drawn in the views and, once
// registered, sent to the loop's breach monitor (connectImagesToLoop: structureCommand() on every
// registrationChanged(), ClearStructure when the image is not registered or has no vessel), the
// frame change `scenario image-guided` uses (planning::loopStructureCommand).
//
// A target picked on the registered image is planned (planning::planFromImage, the entry at the
// RCM) and checked (planning::checkPlan: the slave's workspace, the procedure's limits and the
// clearance from structure() with its margin); refused, the reason is shown and nothing is sent.
// The plan and the registration are recorded in the session (connectImagesToLoop: JSON notes,
// core/session/session_notes, read by `session info --json` and the report).
#include "core/control/control_cycle.hpp"
#include "core/planning/plan_check.hpp"
#include "core/planning/segment_geometry.hpp"
#include "ui/slice_view_state.hpp"
#include "ui/view_state.hpp"

#include <QObject>
#include <QString>
#include <memory>
#include <optional>

class QDockWidget;

namespace ns::sim {
struct PhantomParams;
}

namespace ns::ui {
class ImageViewsPanel;
class MainWindow;
class VolumeOutline;
struct ImagePick;
} // namespace ns::ui

namespace ns::app {

class ConsoleController;
class FiducialRegistration;
class PlanReview;
class SessionRecording;

class ImageGuidance : public QObject {
    Q_OBJECT
public:
    /// Adds the "Images" dock (hidden until asked for in the View menu or images are loaded).
    explicit ImageGuidance(ui::MainWindow& window, QObject* parent = nullptr);
    ~ImageGuidance() override;

    /// The simulated rig's phantom ("Phantom CT" offered), or none (nullptr: a real rig, a replay).
    void setPhantom(const sim::PhantomParams* phantom);
    /// Reads a volume (file or DICOM folder); false with the error shown in the panel (and returned
    /// in lastError()), the shown images unchanged.
    bool loadFile(const QString& path);
    /// The phantom's CT, registered by its known placement; false without a phantom.
    bool loadPhantom();
    /// Shows a volume with its registration (registered false: none) and critical structure.
    void setImages(std::shared_ptr<const imaging::Volume> volume, const imaging::RigidTransform& imageToRobot,
                   bool registered, const QString& description);
    /// The slave's state (needle, plan) drawn in the views; called at display rate.
    void setSlaveState(const ui::SlaveViewState& slave);

    QDockWidget* dock() const { return dock_; }
    ui::ImageViewsPanel* panel() const { return panel_; }
    FiducialRegistration* registration() const { return registration_; }
    const ui::ImageViewState& state() const { return state_; }
    const QString& lastError() const { return lastError_; }
    /// The critical structure (robot frame, m): the image's vessel, when registered and found.
    const std::optional<planning::Capsule>& structure() const { return structure_; }
    /// The loop's command for it (the RCM frame: this robot's RCM is the base frame's origin), or
    /// ClearStructure without one.
    OperatorCommand structureCommand() const;
    /// What a picked target is checked against (default: SlaveGeometry::defaults(), ProcedureConfig{}).
    void setPlanCheck(const SlaveGeometry& slave, const ProcedureConfig& procedure);
    /// The latest plan made on the image and its check (none before the first pick on a registered image).
    const std::optional<planning::Plan>& plan() const { return plan_; }
    const planning::PlanCheck& planCheck() const { return check_; }
    /// The session's records (JSON): the latest plan with its check and TRE estimate ("" without a
    /// plan), the registration now (its transform, FRE, fiducials; "" when not registered).
    std::string planRecord() const;
    std::string registrationRecord() const;

signals:
    /// The shown volume or its registration changed (setImages): structure() and state() are new.
    void registrationChanged();
    /// A target picked on the registered image was planned and checked (plan(), planRecord()).
    void planMade();

private:
    void chooseAndLoad(bool folder);
    void connectPanel();
    void targetPicked(const ui::ImagePick& pick);
    void entryPicked(const ui::ImagePick& pick);
    void showState();
    void showTarget();
    void showFiducials();

    ui::MainWindow& window_;
    QDockWidget* dock_ = nullptr;
    ui::ImageViewsPanel* panel_ = nullptr;
    FiducialRegistration* registration_ = nullptr;
    QString source_; ///< where the shown volume came from (its file, or "Phantom CT")
    std::unique_ptr<ui::VolumeOutline> outline_;
    std::unique_ptr<sim::PhantomParams> phantom_;
    ui::ImageViewState state_;
    ui::SlaveViewState slave_{};
    bool haveSlave_ = false;
    QString lastError_;
    const imaging::Volume* segmented_ = nullptr; ///< the volume vesselLps_ was segmented from
    std::optional<planning::Capsule> vesselLps_; ///< its vessel (LPS), none if not found
    std::optional<planning::Capsule> structure_;
    QString registrationSource_; ///< how the shown registration was made
    SlaveGeometry slaveGeometry_ = SlaveGeometry::defaults();
    ProcedureConfig procedure_{};
    std::optional<planning::Plan> plan_;
    planning::PlanCheck check_{};
    std::optional<double> planTre_; ///< m, predicted at the plan's target
};

/// The images' registration to a (re)started stack: the structure to the controller's loop now and
/// on every registrationChanged(), the registration to the navigation link's plan review, and the
/// registration and every plan into the session (`review`, `recording` may be null). The
/// connections end with the controller.
void connectImagesToLoop(ImageGuidance& images, ConsoleController& controller, PlanReview* review,
                         SessionRecording* recording);

} // namespace ns::app
