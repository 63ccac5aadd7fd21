#include "app/window/image_guidance.hpp"

#include "app/console/console_controller.hpp"
#include "app/console/plan_review.hpp"
#include "app/console/session_recording.hpp"
#include "app/console/view_state_builder.hpp"
#include "app/window/fiducial_registration.hpp"
#include "core/imaging/bead_detector.hpp"
#include "core/imaging/volume_io.hpp"
#include "core/planning/image_structures.hpp"
#include "core/session/session_notes.hpp"
#include "core/text/number_text.hpp"
#include "hardware/sim/phantom_image.hpp"
#include "ui/image_views_panel.hpp"
#include "ui/main_window.hpp"
#include "ui/volume_outline.hpp"
#include "ui/vtk_view.hpp"

#include <QDockWidget>
#include <QFileDialog>
#include <QHBoxLayout>
#include <QLabel>
#include <QMenu>
#include <QPushButton>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkRendererCollection.h>

namespace ns::app {

namespace {

/// "232 x 232 x 76 voxels, 0.50 x 0.50 x 1.00 mm, CT, LPS; registered" and where it came from.
QString describe(const QString& source, const imaging::Volume& v, bool registered)
{
    return ImageGuidance::tr("%1: %2 x %3 x %4 voxels, %5 x %6 x %7 mm, %8, axes %9; %10")
        .arg(source)
        .arg(v.dims[0])
        .arg(v.dims[1])
        .arg(v.dims[2])
        .arg(v.spacing.x() * 1e3, 0, 'f', 2)
        .arg(v.spacing.y() * 1e3, 0, 'f', 2)
        .arg(v.spacing.z() * 1e3, 0, 'f', 2)
        .arg(QString::fromStdString(v.modality), QString::fromStdString(v.patientOrientation()),
             registered ? ImageGuidance::tr("registered to the robot")
                        : ImageGuidance::tr("not registered: the needle planes and planning need a registration"));
}

Json mm3(const Vec3& m)
{
    return Json::array({tidy(m.x() * 1e3), tidy(m.y() * 1e3), tidy(m.z() * 1e3)});
}

Json optionalMm(const std::optional<double>& m)
{
    return m ? Json(tidy(*m * 1e3)) : Json();
}

QString mm(const Vec3& m)
{
    return QStringLiteral("(%1, %2, %3) mm")
        .arg(m.x() * 1e3, 0, 'f', 1)
        .arg(m.y() * 1e3, 0, 'f', 1)
        .arg(m.z() * 1e3, 0, 'f', 1);
}

} // namespace

ImageGuidance::ImageGuidance(ui::MainWindow& window, QObject* parent)
    : QObject(parent), window_(window), outline_(std::make_unique<ui::VolumeOutline>())
{
    dock_ = new QDockWidget(tr("Images"), &window);
    dock_->setObjectName(QStringLiteral("imagesDock"));
    // The six views, and beside them the registration (its fiducials table and buttons).
    auto* content = new QWidget(dock_);
    auto* row = new QHBoxLayout(content);
    row->setContentsMargins(0, 0, 4, 0);
    panel_ = new ui::ImageViewsPanel(content);
    registration_ = new FiducialRegistration(content);
    registration_->setFixedWidth(400);
    row->addWidget(panel_, 1);
    row->addWidget(registration_);
    dock_->setWidget(content);
    // Listed in the View menu and put back on Reset layout; its own window by default (six views
    // want room: a second screen beside the console).
    window.addWindowDock(dock_, QSize(1240, 700));
    vtkRendererCollection* renderers = window.slaveView()->renderWindow()->GetRenderers();
    if (vtkRenderer* slave = renderers->GetFirstRenderer()) outline_->addTo(slave);
    connectPanel();
}

ImageGuidance::~ImageGuidance() = default;

void ImageGuidance::connectPanel()
{
    auto* menu = new QMenu(panel_->loadButton());
    menu->addAction(tr("Image file (NRRD, MetaImage)…"), this, [this] { chooseAndLoad(false); });
    menu->addAction(tr("DICOM series folder…"), this, [this] { chooseAndLoad(true); });
    panel_->loadButton()->setMenu(menu);
    connect(panel_, &ui::ImageViewsPanel::phantomRequested, this, [this] { loadPhantom(); });
    // Hidden, the views are not fed: shown again, they catch up.
    connect(dock_, &QDockWidget::visibilityChanged, this, [this](bool visible) {
        if (visible && state_.volume) showState();
    });
    connect(panel_, &ui::ImageViewsPanel::targetPicked, this, &ImageGuidance::targetPicked);
    connect(panel_, &ui::ImageViewsPanel::entryPicked, this, &ImageGuidance::entryPicked);
    connect(registration_, &FiducialRegistration::registered, this,
            [this](const imaging::RigidTransform& imageToRobot, const QString& summary) {
                registrationSource_ = QStringLiteral("fiducials");
                if (state_.volume)
                    setImages(state_.volume, imageToRobot, true,
                              describe(source_, *state_.volume, true) + QStringLiteral(" (") + summary +
                                  QStringLiteral(")"));
            });
}

void ImageGuidance::showFiducials()
{
    std::vector<Vec3> beads;
    if (state_.volume) {
        for (const imaging::DetectedBead& b : imaging::detectBeads(*state_.volume))
            beads.push_back(b.centroidLps);
    }
    registration_->setImageFiducials(beads);
}

void ImageGuidance::setPhantom(const sim::PhantomParams* phantom)
{
    phantom_ = phantom ? std::make_unique<sim::PhantomParams>(*phantom) : nullptr;
    panel_->setPhantomAvailable(phantom_ != nullptr);
    // The simulated rig's beads are where its configuration puts them: offered, labelled as such.
    std::vector<Vec3> beads;
    for (int n = 0; phantom_ && n < phantom_->features.beadCount; ++n)
        beads.push_back(phantom_->features.beads[static_cast<std::size_t>(n)].centre);
    registration_->setSimulatedBeads(beads);
}

void ImageGuidance::chooseAndLoad(bool folder)
{
    const QString path = folder ? QFileDialog::getExistingDirectory(&window_, tr("Load a DICOM series"))
                                : QFileDialog::getOpenFileName(&window_, tr("Load images"), QString(),
                                                               tr("Images (*.nrrd *.nhdr *.mha *.mhd);;All files (*)"));
    if (!path.isEmpty()) loadFile(path);
}

bool ImageGuidance::loadFile(const QString& path)
{
    Result<imaging::Volume> read = imaging::readVolume(path.toStdString());
    if (!read) {
        lastError_ = QString::fromStdString(read.error().message());
        if (!lastError_.contains(path)) lastError_ = path + QStringLiteral(": ") + lastError_;
        panel_->setVolumeText(tr("Not loaded: %1").arg(lastError_), true);
        dock_->show();
        return false;
    }
    lastError_.clear();
    auto volume = std::make_shared<const imaging::Volume>(std::move(read).value());
    source_ = path;
    setImages(volume, {}, false, describe(path, *volume, false));
    showFiducials();
    return true;
}

bool ImageGuidance::loadPhantom()
{
    if (!phantom_) return false;
    auto volume = std::make_shared<const imaging::Volume>(sim::makePhantomCt(*phantom_));
    // The phantom's placement on the "scanner" is known: its registration, until one is measured.
    source_ = tr("Phantom CT");
    registrationSource_ = QStringLiteral("the phantom's known placement");
    setImages(volume, sim::phantomRobotToImage().inverse(), true,
              describe(source_, *volume, true) + tr(" (by the phantom's known placement)"));
    showFiducials(); // registering them replaces the known placement by a measured one
    return true;
}

void ImageGuidance::setImages(std::shared_ptr<const imaging::Volume> volume,
                              const imaging::RigidTransform& imageToRobot, bool registered, const QString& description)
{
    plan_.reset(); // a plan belongs to its image and registration
    state_.volume = std::move(volume);
    state_.imageToRobot = imageToRobot;
    state_.registered = registered && state_.volume;
    if (state_.volume.get() != segmented_) { // a new image: its vessel, once
        segmented_ = state_.volume.get();
        vesselLps_.reset();
        if (state_.volume) {
            if (auto vessel = planning::segmentVessel(*state_.volume)) vesselLps_ = vessel->capsule;
        }
    }
    structure_.reset();
    if (state_.registered && vesselLps_)
        structure_ = planning::capsuleInRobot(*vesselLps_, imageToRobot, "vessel (segmented from the image)");
    state_.hasCriticalStructure = structure_.has_value();
    if (structure_) state_.criticalStructure = {structure_->from, structure_->to, structure_->radius};
    panel_->setVolumeText(description, false);
    if (haveSlave_ && slave_.targetSet && state_.registered) {
        state_.target = slave_.target;
        panel_->setState(state_); // the new volume first, then its planes through the target
        showTarget();
    }
    outline_->setVolume(state_.volume.get(), state_.imageToRobot, state_.registered);
    dock_->show();
    dock_->raise();
    showState();
    emit registrationChanged();
}

OperatorCommand ImageGuidance::structureCommand() const
{
    if (!structure_) return {OperatorAction::ClearStructure};
    return planning::loopStructureCommand(*structure_, Vec3::Zero());
}

void ImageGuidance::setSlaveState(const ui::SlaveViewState& slave)
{
    if (haveSlave_ && slave == slave_) return;
    const bool newTarget = slave.targetSet && (!haveSlave_ || !slave_.targetSet || slave.target != slave_.target);
    slave_ = slave;
    haveSlave_ = true;
    fillImageViewState(slave_, state_);
    registration_->setTip(state_.needleKnown ? std::optional<Vec3>(state_.needleTip()) : std::nullopt);
    if (newTarget && state_.registered) showTarget();
    if (state_.volume && dock_->isVisible()) showState();
}

void ImageGuidance::showTarget()
{
    // A new plan: the patient's planes go through its target (scrolling moves them on from there).
    const Vec3 lps = state_.imageToRobot.inverse().apply(state_.target);
    for (std::size_t i = 0; i < 3; ++i)
        panel_->view(ui::kSliceOrientations[i])->showPoint(lps);
}

void ImageGuidance::showState()
{
    if (!haveSlave_) state_.needleKnown = false;
    panel_->setState(state_);
    std::array<ui::SlicePlane, 3> planes;
    std::array<ui::SliceField, 3> fields;
    for (std::size_t i = 0; i < 3; ++i) {
        const ui::SliceView* v = panel_->view(ui::kSliceOrientations[i]);
        planes[i] = v->plane();
        fields[i] = v->field();
    }
    outline_->setSlices(planes, fields);
    window_.slaveView()->requestInsetRender();
}

void ImageGuidance::targetPicked(const ui::ImagePick& pick)
{
    showState(); // the other planes moved through the point: the 3D view's slices too
    registration_->setTarget(pick.lps);
    if (!state_.registered) {
        panel_->setVolumeText(tr("No registration: a target picked on this image cannot be planned (type it in mm, "
                                 "or register the image first)"),
                              true);
        return;
    }
    // The entry is the RCM (the base frame's origin) on this robot: the plan from it, checked.
    plan_ = planning::planFromImage(state_.imageToRobot, state_.imageToRobot.inverse().apply(Vec3::Zero()), pick.lps);
    check_ = planning::checkPlan(*plan_, slaveGeometry_, procedure_, structure_ ? &*structure_ : nullptr);
    const bool byFiducials = registrationSource_ == QStringLiteral("fiducials");
    planTre_ = byFiducials ? registration_->predictedTre() : std::nullopt;
    emit planMade();
    const Vec3 robot = plan_->targetRobot;
    const QString said = QString::fromStdString(planning::describe(check_));
    if (!check_.ok()) {
        panel_->pickLabel()->setText(panel_->pickLabel()->text() +
                                     tr("; robot %1: plan refused: %2").arg(mm(robot), said));
        return;
    }
    // The same path as the typed millimetres: the procedure checks and announces the plan.
    emit window_.setTargetRequested(robot.x(), robot.y(), robot.z());
    panel_->pickLabel()->setText(panel_->pickLabel()->text() +
                                 tr("; robot %1: sent as the target (%2)").arg(mm(robot), said));
}

void ImageGuidance::setPlanCheck(const SlaveGeometry& slave, const ProcedureConfig& procedure)
{
    slaveGeometry_ = slave;
    procedure_ = procedure;
}

std::string ImageGuidance::planRecord() const
{
    if (!plan_) return {};
    const planning::PlanClearance& c = check_.clearance;
    const Json j = {{"target_lps_mm", mm3(plan_->targetLps)},
                    {"target_robot_mm", mm3(plan_->targetRobot)},
                    {"entry_lps_mm", mm3(plan_->entryLps)},
                    {"entry_robot_mm", mm3(plan_->entryRobot)},
                    {"reachable", check_.ok()},
                    {"limit", planning::toString(check_.limit)},
                    {"check", planning::describe(check_)},
                    {"depth_mm", tidy(check_.depth * 1e3)},
                    {"structure", c.checked ? Json(c.structure) : Json()},
                    {"min_clearance_mm", c.checked ? Json(tidy(c.distance * 1e3)) : Json()},
                    {"margin_mm", tidy(procedure_.clearanceMargin * 1e3)},
                    {"tre_estimate_mm", optionalMm(planTre_)}};
    return j.dump();
}

std::string ImageGuidance::registrationRecord() const
{
    if (!state_.registered) return {};
    const imaging::RigidTransform& t = state_.imageToRobot;
    Json rotation = Json::array();
    for (int r = 0; r < 3; ++r)
        rotation.push_back({tidy(t.rotation(r, 0)), tidy(t.rotation(r, 1)), tidy(t.rotation(r, 2))});
    Json j = {{"source", registrationSource_.toStdString()},
              {"image", source_.toStdString()},
              {"rotation", rotation},
              {"translation_mm", mm3(t.translation)}};
    const std::optional<imaging::Registration>& reg = registration_->registration();
    if (registrationSource_ == QStringLiteral("fiducials") && reg) {
        Json fiducials = Json::array(), excluded = Json::array();
        for (int n = 0; n < registration_->count(); ++n) {
            const FiducialRegistration::Fiducial& f = registration_->fiducial(n);
            fiducials.push_back({{"image_lps_mm", mm3(f.image)},
                                 {"robot_mm", f.robot ? mm3(*f.robot) : Json()},
                                 {"used", f.included && f.robot},
                                 {"error_mm", optionalMm(f.error)}});
            if (!f.included) excluded.push_back(n);
        }
        j["fre_mm"] = tidy(reg->fre * 1e3);
        j["fiducials"] = fiducials;
        j["excluded"] = excluded;
        j["warnings"] = reg->warnings;
    } else {
        j["fre_mm"] = nullptr; // not measured
    }
    return j.dump();
}

void ImageGuidance::entryPicked(const ui::ImagePick& pick)
{
    showState();
    if (!state_.registered) return;
    // On this robot the entry is the RCM (the base frame's origin): the pick says how far it lies.
    const Vec3 robot = state_.imageToRobot.apply(pick.lps);
    panel_->pickLabel()->setText(
        panel_->pickLabel()->text() +
        tr("; robot %1, %2 mm from the RCM (the entry)").arg(mm(robot)).arg(robot.norm() * 1e3, 0, 'f', 1));
}

void connectImagesToLoop(ImageGuidance& images, ConsoleController& controller, PlanReview* review,
                         SessionRecording* recording)
{
    const auto send = [&images, &controller, review, recording](bool clear) {
        if (clear || images.structure()) controller.send(images.structureCommand());
        const std::string record = images.registrationRecord();
        if (recording && !record.empty())
            recording->recordImageGuidance(controller.snapshot().sample.time, kImageRegistrationNote, record);
        if (!review) return;
        // Targets sent in the image frame go through the console's registration (unless one was received).
        const ui::ImageViewState& s = images.state();
        review->setConsoleRegistration(
            s.registered ? std::optional(rasToRobotFromLps(s.imageToRobot.rotation, s.imageToRobot.translation))
                         : std::nullopt);
    };
    QObject::connect(&images, &ImageGuidance::registrationChanged, &controller, [send] { send(true); });
    if (recording) {
        QObject::connect(&images, &ImageGuidance::planMade, &controller, [&images, &controller, recording] {
            recording->recordImageGuidance(controller.snapshot().sample.time, kImagePlanNote, images.planRecord());
        });
    }
    send(false); // a new loop has no structure to clear
}

} // namespace ns::app
