#include "app/window/image_guidance.hpp"

#include "app/console/view_state_builder.hpp"
#include "app/window/fiducial_registration.hpp"
#include "core/imaging/bead_detector.hpp"
#include "core/imaging/volume_io.hpp"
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
    setImages(volume, sim::phantomRobotToImage().inverse(), true,
              describe(source_, *volume, true) + tr(" (by the phantom's known placement)"));
    showFiducials(); // registering them replaces the known placement by a measured one
    return true;
}

void ImageGuidance::setImages(std::shared_ptr<const imaging::Volume> volume,
                              const imaging::RigidTransform& imageToRobot, bool registered, const QString& description)
{
    state_.volume = std::move(volume);
    state_.imageToRobot = imageToRobot;
    state_.registered = registered && state_.volume;
    state_.hasCriticalStructure = false;
    if (phantom_ && state_.registered && phantom_->features.hasVessel) {
        const sim::PhantomVessel& v = phantom_->features.vessel;
        state_.hasCriticalStructure = true;
        state_.criticalStructure = {v.from, v.to, v.radius};
    }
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
    window_.slaveView()->requestRender();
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
    const Vec3 robot = state_.imageToRobot.apply(pick.lps);
    // The same path as the typed millimetres: the procedure checks and announces the plan.
    emit window_.setTargetRequested(robot.x(), robot.y(), robot.z());
    panel_->pickLabel()->setText(panel_->pickLabel()->text() + tr("; robot %1: sent as the target").arg(mm(robot)));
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

} // namespace ns::app
