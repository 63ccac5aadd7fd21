#include "ui/slice_view.hpp"

#include <QFocusEvent>
#include <QKeyEvent>
#include <QMouseEvent>
#include <QWheelEvent>
#include <algorithm>
#include <cmath>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkImageActor.h>
#include <vtkImageData.h>
#include <vtkImageMapper3D.h>
#include <vtkImageProperty.h>
#include <vtkImageReslice.h>
#include <vtkMatrix4x4.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkShortArray.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

namespace ns::ui {

namespace {
constexpr double kMm = 1e3;
constexpr double kOverlayZ = 0.5;       // mm towards the camera: the overlays lie over the slice
constexpr double kClickSlop = 4.0;      // px a press may move and still be a click
constexpr double kBackgroundHu = -3024; // outside the volume (CT's "no data")
constexpr double kNeedleMarginMm = 15;  // the needle planes show this much above the RCM
constexpr double kPi = 3.14159265358979323846;

const std::array<Vec3, SliceView::kLayerCount> kLayerColours{{
    {0.20, 0.90, 0.35}, // plan: path (dashed), entry and target (as in the slave view)
    {0.35, 0.85, 1.00}, // needle shaft
    {1.00, 0.85, 0.20}, // tip
    {1.00, 0.25, 0.25}, // critical structure
    {1.00, 0.30, 1.00}, // target pick
    {1.00, 0.60, 0.10}, // entry pick
    {0.95, 0.95, 0.95}, // keyboard crosshair
}};

/// The anatomical letter of a direction's dominant LPS component.
char letterOf(const Vec3& d)
{
    int axis = 0;
    for (int i = 1; i < 3; ++i) {
        if (std::abs(d[i]) > std::abs(d[axis])) axis = i;
    }
    static constexpr char kPlus[] = {'L', 'P', 'S'}, kMinus[] = {'R', 'A', 'I'};
    return d[axis] >= 0 ? kPlus[axis] : kMinus[axis];
}

vtkSmartPointer<vtkTextActor> makeText(vtkRenderer* renderer, int size, const Vec3& rgb)
{
    auto t = vtkSmartPointer<vtkTextActor>::New();
    t->GetTextProperty()->SetFontSize(size);
    t->GetTextProperty()->SetColor(rgb.x(), rgb.y(), rgb.z());
    t->GetTextProperty()->SetFontFamilyToArial();
    t->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    renderer->AddActor2D(t);
    return t;
}
} // namespace

void SliceView::LineLayer::clear()
{
    points->Reset();
    lines->Reset();
}

void SliceView::LineLayer::polyline(const std::vector<Eigen::Vector2d>& pts, bool closed)
{
    if (pts.size() < 2) return;
    const vtkIdType first = points->GetNumberOfPoints();
    for (const auto& p : pts)
        points->InsertNextPoint(p.x(), p.y(), kOverlayZ);
    const auto n = static_cast<vtkIdType>(pts.size());
    lines->InsertNextCell(closed ? n + 1 : n);
    for (vtkIdType i = 0; i < n; ++i)
        lines->InsertCellPoint(first + i);
    if (closed) lines->InsertCellPoint(first);
}

void SliceView::LineLayer::segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b)
{
    polyline({a, b}, false);
}

void SliceView::LineLayer::dashed(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double onMm, double offMm)
{
    const double length = (b - a).norm();
    if (length < 1e-9) return;
    const Eigen::Vector2d d = (b - a) / length;
    for (double s = 0; s < length; s += onMm + offMm)
        segment(a + s * d, a + std::min(length, s + onMm) * d);
}

void SliceView::LineLayer::circle(const Eigen::Vector2d& c, double radiusMm)
{
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 24; ++i) {
        const double t = 2 * kPi * i / 24;
        pts.emplace_back(c + radiusMm * Eigen::Vector2d(std::cos(t), std::sin(t)));
    }
    polyline(pts, true);
}

void SliceView::LineLayer::cross(const Eigen::Vector2d& c, double halfMm)
{
    segment(c - Eigen::Vector2d(halfMm, 0), c + Eigen::Vector2d(halfMm, 0));
    segment(c - Eigen::Vector2d(0, halfMm), c + Eigen::Vector2d(0, halfMm));
}

void SliceView::LineLayer::commit(bool visible)
{
    points->Modified();
    lines->Modified();
    data->Modified();
    actor->SetVisibility(visible && points->GetNumberOfPoints() > 0);
}

SliceView::SliceView(SliceOrientation orientation, QWidget* parent) : VtkView(parent), orientation_(orientation)
{
    buildPipeline();
    buildTexts();
    setAccessibleName(tr("%1 view").arg(tr(sliceOrientationName(orientation))));
    setAccessibleDescription(tr("Image slice. Arrows: move the crosshair one voxel, Enter: pick the target there "
                                "(Shift+Enter: entry); click: target, Shift+click: entry; wheel or PgUp/PgDn: "
                                "scroll; right drag or Shift+arrows: window/level; 1-4: presets"));
    setFocusPolicy(Qt::StrongFocus);
    refresh();
}

SliceView::~SliceView() = default;

void SliceView::buildPipeline()
{
    renderer_ = vtkSmartPointer<vtkRenderer>::New();
    renderer_->SetBackground(0.05, 0.05, 0.07);
    renderer_->GetActiveCamera()->ParallelProjectionOn();
    addRenderer(renderer_);

    input_ = vtkSmartPointer<vtkImageData>::New();
    reslice_ = vtkSmartPointer<vtkImageReslice>::New();
    reslice_->SetInputData(input_);
    reslice_->SetOutputDimensionality(2);
    reslice_->SetInterpolationModeToLinear();
    reslice_->SetBackgroundLevel(kBackgroundHu);
    reslice_->AutoCropOutputOff();
    // One slice of at most a few hundred pixels a side: on the GUI thread, not handed to a pool
    // (waking and joining worker threads cost more than the slice, and on a 2-core machine they
    // took the real-time loop's neighbour core). The same for the texture's window/level.
    reslice_->SetEnableSMP(false);
    reslice_->SetNumberOfThreads(1);
    image_ = vtkSmartPointer<vtkImageActor>::New();
    image_->GetMapper()->SetInputConnection(reslice_->GetOutputPort());
    image_->GetMapper()->SetNumberOfThreads(1);
    image_->GetProperty()->SetInterpolationTypeToNearest(); // a screen pixel shows one resliced pixel
    image_->SetVisibility(false);
    renderer_->AddActor(image_);

    for (int i = 0; i < kLayerCount; ++i) {
        LineLayer& l = layers_[static_cast<std::size_t>(i)];
        l.points = vtkSmartPointer<vtkPoints>::New();
        l.lines = vtkSmartPointer<vtkCellArray>::New();
        l.data = vtkSmartPointer<vtkPolyData>::New();
        l.data->SetPoints(l.points);
        l.data->SetLines(l.lines);
        auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
        mapper->SetInputData(l.data);
        l.actor = vtkSmartPointer<vtkActor>::New();
        l.actor->SetMapper(mapper);
        const Vec3& c = kLayerColours[static_cast<std::size_t>(i)];
        l.actor->GetProperty()->SetColor(c.x(), c.y(), c.z());
        l.actor->GetProperty()->SetLighting(false);
        l.actor->GetProperty()->SetLineWidth(2);
        l.actor->SetVisibility(false);
        renderer_->AddActor(l.actor);
    }
}

void SliceView::buildTexts()
{
    const Vec3 white(0.92, 0.92, 0.95), yellow(1.0, 0.85, 0.35);
    title_ = makeText(renderer_, 13, white);
    title_->GetTextProperty()->SetVerticalJustificationToTop();
    title_->GetPositionCoordinate()->SetValue(0.01, 0.99);
    wlText_ = makeText(renderer_, 12, white);
    wlText_->GetPositionCoordinate()->SetValue(0.01, 0.01);
    message_ = makeText(renderer_, 13, yellow);
    message_->GetTextProperty()->SetJustificationToCentered();
    message_->GetTextProperty()->SetVerticalJustificationToCentered();
    message_->GetPositionCoordinate()->SetValue(0.5, 0.5);
    const std::array<std::array<double, 2>, 4> at{{{0.99, 0.5}, {0.01, 0.5}, {0.5, 0.99}, {0.5, 0.01}}};
    for (std::size_t i = 0; i < 4; ++i) {
        edgeLetters_[i] = makeText(renderer_, 13, yellow);
        vtkTextProperty* p = edgeLetters_[i]->GetTextProperty();
        p->SetJustification(i == 0 ? VTK_TEXT_RIGHT : i == 1 ? VTK_TEXT_LEFT : VTK_TEXT_CENTERED);
        p->SetVerticalJustification(i == 2 ? VTK_TEXT_TOP : i == 3 ? VTK_TEXT_BOTTOM : VTK_TEXT_CENTERED);
        edgeLetters_[i]->GetPositionCoordinate()->SetValue(at[i][0], at[i][1]);
    }
}

void SliceView::setVolume(const std::shared_ptr<const imaging::Volume>& volume)
{
    volume_ = volume;
    if (!volume_) return;
    const imaging::Volume& v = *volume_;
    // The voxels as they are (i fastest): VTK's arrays have no const view, and the reslice only
    // reads them; volume_ keeps them alive.
    auto scalars = vtkSmartPointer<vtkShortArray>::New();
    scalars->SetArray(const_cast<std::int16_t*>(v.voxels.data()), static_cast<vtkIdType>(v.voxels.size()), 1);
    auto data = vtkSmartPointer<vtkImageData>::New();
    data->SetDimensions(v.dims[0], v.dims[1], v.dims[2]);
    data->SetSpacing(v.spacing.x() * kMm, v.spacing.y() * kMm, v.spacing.z() * kMm);
    data->SetOrigin(0, 0, 0);
    data->GetPointData()->SetScalars(scalars);
    input_ = data;
    reslice_->SetInputData(input_);
    shownAxes_.setZero();
    const Vec3 centre = volumeCentre(v);
    position_ = isOrthogonal(orientation_) ? centre[scrollAxis(orientation_)] : 0.0;
    field_ = isOrthogonal(orientation_) ? orthogonalField(v, orthogonalPlane(orientation_, centre))
                                        : squareField(v, volumeExtent(v) * kMm);
    fitCamera();
}

void SliceView::setState(const ImageViewState& state)
{
    const bool newVolume = state.volume != volume_;
    state_ = state;
    if (newVolume) {
        clearPicks();
        crosshair_.reset();
        setVolume(state.volume);
    }
    refresh();
}

bool SliceView::computePlane()
{
    if (!volume_) return false;
    const imaging::Volume& v = *volume_;
    if (isOrthogonal(orientation_)) {
        Vec3 through = volumeCentre(v);
        through[scrollAxis(orientation_)] = position_;
        plane_ = orthogonalPlane(orientation_, through);
        return true;
    }
    if (!state_.registered || !state_.needleKnown || state_.needleAxis.norm() < 1e-9) return false;
    const Vec3 axis = state_.needleAxis.normalized();
    const double half = 0.5 * volumeExtent(v);
    const Vec3 centre = state_.rcm - (half - kNeedleMarginMm / kMm) * axis;
    SlicePlane robot = needlePlaneRobot(orientation_, axis, centre, state_.needleTip());
    robot.origin += position_ * robot.normal();
    plane_ = toImage(robot, state_.imageToRobot);
    return true;
}

void SliceView::applyPlane()
{
    const Eigen::Matrix4d m = resliceAxes(*volume_, plane_);
    if (m != shownAxes_) {
        auto axes = vtkSmartPointer<vtkMatrix4x4>::New();
        for (int r = 0; r < 4; ++r) {
            for (int c = 0; c < 4; ++c)
                axes->SetElement(r, c, m(r, c));
        }
        reslice_->SetResliceAxes(axes);
        reslice_->SetOutputSpacing(field_.spacing, field_.spacing, 1);
        reslice_->SetOutputOrigin(field_.a0, field_.b0, 0);
        reslice_->SetOutputExtent(0, field_.nx - 1, 0, field_.ny - 1, 0, 0);
        shownAxes_ = m;
    }
    vtkImageProperty* p = image_->GetProperty();
    if (p->GetColorWindow() != windowLevel_.window || p->GetColorLevel() != windowLevel_.level) {
        p->SetColorWindow(windowLevel_.window);
        p->SetColorLevel(windowLevel_.level);
    }
}

void SliceView::refresh()
{
    showing_ = computePlane();
    image_->SetVisibility(showing_);
    if (showing_) applyPlane();
    updateOverlays();
    updateTexts();
    update();
}

Eigen::Vector2d SliceView::onPlane(const Vec3& lps) const
{
    const Vec3 p = plane_.toPlane(lps);
    return {p.x(), p.y()};
}

void SliceView::updateOverlays()
{
    for (auto& l : layers_)
        l.clear();
    const bool robot = showing_ && state_.registered;
    if (robot) {
        const imaging::RigidTransform toLps = state_.imageToRobot.inverse();
        const auto at = [&](const Vec3& r) { return onPlane(toLps.apply(r)); };
        if (state_.planSet) {
            LineLayer& plan = layers_[kPlanLayer];
            plan.dashed(at(state_.entry), at(state_.target), 3.0, 2.0);
            plan.circle(at(state_.target), 2.5);
            plan.cross(at(state_.target), 1.2);
            plan.circle(at(state_.entry), 1.5);
        }
        if (state_.needleKnown) {
            const Vec3 tip = state_.needleTip();
            const double shaft = std::max(0.0, state_.needleDepth) + kNeedleMarginMm / kMm;
            layers_[kNeedleLayer].segment(at(tip), at(tip + shaft * state_.needleAxis.normalized()));
            layers_[kTipLayer].circle(at(tip), 1.2);
        }
        if (state_.hasCriticalStructure) {
            const CapsuleOverlay& c = state_.criticalStructure;
            const CapsuleOverlay lps{toLps.apply(c.from), toLps.apply(c.to), c.radius};
            layers_[kCriticalLayer].polyline(capsuleSection(lps, plane_), true);
        }
    }
    if (showing_ && targetPick_) layers_[kTargetPickLayer].cross(onPlane(targetPick_->lps), 3.0);
    if (showing_ && entryPick_) layers_[kEntryPickLayer].cross(onPlane(entryPick_->lps), 3.0);
    if (showing_ && crosshair_ && isOrthogonal(orientation_)) {
        LineLayer& c = layers_[kCrosshairLayer];
        const Eigen::Vector2d& x = *crosshair_;
        for (const Eigen::Vector2d& d : {Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)}) {
            c.segment(x + 1.5 * d, x + 6.0 * d); // open in the middle: the voxel under it stays visible
            c.segment(x - 1.5 * d, x - 6.0 * d);
        }
    }
    for (auto& l : layers_)
        l.commit(overlaysVisible_);
}

QString SliceView::positionText() const
{
    const QString name = tr(sliceOrientationName(orientation_));
    if (isOrthogonal(orientation_)) {
        Vec3 d = Vec3::Zero();
        d[scrollAxis(orientation_)] = position_ >= 0 ? 1 : -1;
        return QStringLiteral("%1  %2 %3 mm")
            .arg(name)
            .arg(QChar(letterOf(d)))
            .arg(std::abs(position_) * kMm, 0, 'f', 1);
    }
    return QStringLiteral("%1  %2%3 mm")
        .arg(name, position_ >= 0 ? QStringLiteral("+") : QStringLiteral("-"))
        .arg(std::abs(position_) * kMm, 0, 'f', 1);
}

QString SliceView::windowLevelText() const
{
    return QStringLiteral("W %1  L %2").arg(windowLevel_.window, 0, 'f', 0).arg(windowLevel_.level, 0, 'f', 0);
}

void SliceView::updateTexts()
{
    const auto set = [](vtkTextActor* t, const QString& s) {
        const QByteArray utf8 = s.toUtf8();
        if (!t->GetInput() || utf8 != t->GetInput()) t->SetInput(utf8.constData());
    };
    set(title_,
        positionText().replace(QStringLiteral("  "), QStringLiteral("\n"))); // two lines: clear of the top letter
    set(wlText_, showing_ ? windowLevelText() : QString());
    QString message;
    if (!volume_) {
        message = tr("No image loaded");
    } else if (!showing_) {
        message = state_.registered ? tr("No needle pose yet") : tr("Needle planes need a registration");
    }
    set(message_, message);
    const std::array<Vec3, 4> dirs{plane_.u, -plane_.u, plane_.v, -plane_.v};
    for (std::size_t i = 0; i < 4; ++i)
        set(edgeLetters_[i], showing_ ? QString(QChar(letterOf(dirs[i]))) : QString());
    setToolTip(positionText() + QStringLiteral("\n") + windowLevelText());
}

void SliceView::fitCamera()
{
    const double w = field_.nx * field_.spacing, h = field_.ny * field_.spacing;
    const double cx = field_.a0 + 0.5 * (field_.nx - 1) * field_.spacing;
    const double cy = field_.b0 + 0.5 * (field_.ny - 1) * field_.spacing;
    const double aspect = width() > 0 && height() > 0 ? static_cast<double>(width()) / height() : 1.0;
    vtkCamera* camera = renderer_->GetActiveCamera();
    camera->SetFocalPoint(cx, cy, 0);
    camera->SetPosition(cx, cy, 1000);
    camera->SetViewUp(0, 1, 0);
    camera->SetParallelScale(0.5 * std::max(h, w / aspect));
    camera->SetClippingRange(1, 2000);
    update();
}

void SliceView::resizeEvent(QResizeEvent* event)
{
    VtkView::resizeEvent(event);
    fitCamera();
}

void SliceView::setWindowLevel(const WindowLevel& wl)
{
    WindowLevel next{std::clamp(wl.window, 1.0, 10000.0), std::clamp(wl.level, -3000.0, 5000.0)};
    if (next == windowLevel_) return;
    windowLevel_ = next;
    refresh();
    emit windowLevelChanged(windowLevel_);
}

void SliceView::setSlicePosition(double position)
{
    if (volume_ && isOrthogonal(orientation_)) {
        const int axis = scrollAxis(orientation_);
        double lo = 1e9, hi = -1e9;
        for (const Vec3& c : volumeCorners(*volume_)) {
            lo = std::min(lo, c[axis]);
            hi = std::max(hi, c[axis]);
        }
        position = std::clamp(position, lo, hi);
    } else if (volume_) {
        const double half = 0.5 * volumeExtent(*volume_);
        position = std::clamp(position, -half, half);
    }
    if (position == position_) return;
    position_ = position;
    refresh();
    emit slicePositionChanged(position_);
    if (crosshair_ && isOrthogonal(orientation_)) emit crosshairMoved(crosshairText()); // on the new slice
}

double SliceView::sliceStep() const
{
    if (!volume_) return 1e-3;
    return isOrthogonal(orientation_) ? scrollStep(*volume_, orientation_) : volume_->spacing.minCoeff();
}

void SliceView::scrollSlices(int steps)
{
    setSlicePosition(position_ + steps * sliceStep());
}

void SliceView::showPoint(const Vec3& lps)
{
    if (isOrthogonal(orientation_)) setSlicePosition(lps[scrollAxis(orientation_)]);
}

void SliceView::clearPicks()
{
    targetPick_.reset();
    entryPick_.reset();
    updateOverlays();
    update();
}

void SliceView::setOverlaysVisible(bool on)
{
    overlaysVisible_ = on;
    refresh();
}

vtkActor* SliceView::layerActor(Layer layer) const
{
    return layers_[static_cast<std::size_t>(layer)].actor.Get();
}

Vec3 SliceView::layerColour(Layer layer)
{
    return kLayerColours[static_cast<std::size_t>(layer)];
}

std::optional<Vec3> SliceView::lpsAt(const QPointF& pos) const
{
    if (!showing_) return std::nullopt;
    const double dpr = devicePixelRatioF();
    const double h = std::max(1.0, std::round(height() * dpr));
    // VTK's display y runs up; a pixel's centre is half a pixel in.
    renderer_->SetDisplayPoint(pos.x() * dpr + 0.5, h - pos.y() * dpr - 0.5, 0);
    renderer_->DisplayToWorld();
    double w[4];
    renderer_->GetWorldPoint(w);
    if (w[3] != 0) {
        for (int i = 0; i < 3; ++i)
            w[i] /= w[3];
    }
    return plane_.toLps(w[0], w[1]);
}

QPointF SliceView::positionOf(const Vec3& lps) const
{
    const Eigen::Vector2d p = onPlane(lps);
    const double dpr = devicePixelRatioF();
    const double h = std::max(1.0, std::round(height() * dpr));
    renderer_->SetWorldPoint(p.x(), p.y(), 0, 1);
    renderer_->WorldToDisplay();
    double d[3];
    renderer_->GetDisplayPoint(d);
    return {(d[0] - 0.5) / dpr, (h - d[1] - 0.5) / dpr};
}

void SliceView::pick(const QPointF& pos, bool entry)
{
    if (!isOrthogonal(orientation_)) return;
    const std::optional<Vec3> lps = lpsAt(pos);
    if (!lps) return;
    pickAt(*lps, entry);
}

bool SliceView::pickAt(const Vec3& lps, bool entry)
{
    // Mouse and keyboard alike: the picked point, its marker, the crosshair on it, the signal.
    const ImagePick p{lps, volume_->lpsToIjk(lps)};
    if (!insideVolume(*volume_, p.ijk)) return false;
    (entry ? entryPick_ : targetPick_) = p;
    crosshair_ = onPlane(lps);
    updateOverlays();
    update();
    emit crosshairMoved(crosshairText());
    if (entry) {
        emit entryPicked(p);
    } else {
        emit targetPicked(p);
    }
    return true;
}

std::optional<Vec3> SliceView::crosshair() const
{
    if (!showing_ || !crosshair_ || !isOrthogonal(orientation_)) return std::nullopt;
    return plane_.toLps(crosshair_->x(), crosshair_->y());
}

void SliceView::showCrosshair()
{
    if (crosshair_ || !showing_ || !isOrthogonal(orientation_)) return;
    // First shown: on the target picked last, else in the middle of the slice.
    crosshair_ = targetPick_ ? onPlane(targetPick_->lps)
                             : Eigen::Vector2d(field_.a0 + 0.5 * (field_.nx - 1) * field_.spacing,
                                               field_.b0 + 0.5 * (field_.ny - 1) * field_.spacing);
    updateOverlays();
    update();
    emit crosshairMoved(crosshairText());
}

void SliceView::moveCrosshair(int right, int up)
{
    if (!showing_ || !isOrthogonal(orientation_)) return;
    showCrosshair();
    const double step = volume_->spacing.minCoeff() * kMm; // one voxel (the finest spacing)
    const Eigen::Vector2d next = *crosshair_ + step * Eigen::Vector2d(right, up);
    // Kept on the resliced field (the volume's box on this plane).
    const double a1 = field_.a0 + (field_.nx - 1) * field_.spacing, b1 = field_.b0 + (field_.ny - 1) * field_.spacing;
    crosshair_ = Eigen::Vector2d(std::clamp(next.x(), field_.a0, a1), std::clamp(next.y(), field_.b0, b1));
    updateOverlays();
    update();
    emit crosshairMoved(crosshairText());
}

bool SliceView::pickAtCrosshair(bool entry)
{
    const std::optional<Vec3> lps = crosshair();
    return lps && pickAt(*lps, entry);
}

QString SliceView::crosshairText() const
{
    const std::optional<Vec3> lps = crosshair();
    if (!lps) return {};
    const Vec3 ijk = volume_->lpsToIjk(*lps);
    QString text = tr("%1 crosshair: LPS (%2, %3, %4) mm, voxel (%5, %6, %7)")
                       .arg(tr(sliceOrientationName(orientation_)))
                       .arg(lps->x() * kMm, 0, 'f', 1)
                       .arg(lps->y() * kMm, 0, 'f', 1)
                       .arg(lps->z() * kMm, 0, 'f', 1)
                       .arg(ijk.x(), 0, 'f', 1)
                       .arg(ijk.y(), 0, 'f', 1)
                       .arg(ijk.z(), 0, 'f', 1);
    if (insideVolume(*volume_, ijk)) {
        const auto at = [&](int a) {
            return std::clamp(static_cast<int>(std::lround(ijk[a])), 0, volume_->dims[static_cast<std::size_t>(a)] - 1);
        };
        text += tr(", %1 HU").arg(volume_->at(at(0), at(1), at(2)));
    } else {
        text += tr(", outside the volume");
    }
    if (state_.registered) {
        const Vec3 robot = state_.imageToRobot.apply(*lps);
        text += tr(", robot (%1, %2, %3) mm")
                    .arg(robot.x() * kMm, 0, 'f', 1)
                    .arg(robot.y() * kMm, 0, 'f', 1)
                    .arg(robot.z() * kMm, 0, 'f', 1);
    }
    return text;
}

void SliceView::focusInEvent(QFocusEvent* event)
{
    VtkView::focusInEvent(event);
    showCrosshair(); // a left click then moves it where it picks
}

void SliceView::mousePressEvent(QMouseEvent* event)
{
    setFocus(Qt::MouseFocusReason);
    if (event->button() == Qt::LeftButton) {
        leftDown_ = true;
        leftMoved_ = false;
        pressPos_ = event->position();
    } else if (event->button() == Qt::RightButton) {
        rightDown_ = true;
        pressPos_ = event->position();
        dragStart_ = windowLevel_;
    }
    event->accept();
}

void SliceView::mouseMoveEvent(QMouseEvent* event)
{
    const QPointF d = event->position() - pressPos_;
    if (leftDown_ && std::hypot(d.x(), d.y()) > kClickSlop) leftMoved_ = true;
    if (rightDown_) {
        // Right: wider window; up: higher level (darker). 200 px double the window.
        setWindowLevel({dragStart_.window * std::exp2(d.x() / 200.0), dragStart_.level - 2.0 * d.y()});
    }
    event->accept();
}

void SliceView::mouseReleaseEvent(QMouseEvent* event)
{
    if (event->button() == Qt::LeftButton) {
        if (leftDown_ && !leftMoved_) pick(event->position(), event->modifiers() & Qt::ShiftModifier);
        leftDown_ = false;
    } else if (event->button() == Qt::RightButton) {
        rightDown_ = false;
    }
    event->accept();
}

void SliceView::mouseDoubleClickEvent(QMouseEvent* event)
{
    event->accept(); // a second click of a double click is no second pick
}

void SliceView::wheelEvent(QWheelEvent* event)
{
    const int steps = event->angleDelta().y() / 120;
    if (steps != 0) scrollSlices(steps);
    event->accept();
}

bool SliceView::handlesKey(const QKeyEvent* e) const
{
    const Qt::KeyboardModifiers mods = e->modifiers() & ~Qt::KeypadModifier;
    switch (e->key()) {
    case Qt::Key_PageUp:
    case Qt::Key_PageDown: return mods == Qt::NoModifier;
    case Qt::Key_Return:
    case Qt::Key_Enter: return (mods == Qt::NoModifier || mods == Qt::ShiftModifier) && isOrthogonal(orientation_);
    case Qt::Key_Left:
    case Qt::Key_Right:
    case Qt::Key_Up:
    case Qt::Key_Down: return mods == Qt::NoModifier || mods == Qt::ShiftModifier;
    case Qt::Key_1:
    case Qt::Key_2:
    case Qt::Key_3:
    case Qt::Key_4:
    case Qt::Key_O: return mods == Qt::NoModifier;
    default: return false;
    }
}

bool SliceView::event(QEvent* event)
{
    // The window's shortcuts (the virtual master's arrows and PgUp/PgDn) yield to a focused view.
    if (event->type() == QEvent::ShortcutOverride && handlesKey(static_cast<QKeyEvent*>(event))) {
        event->accept();
        return true;
    }
    return VtkView::event(event);
}

void SliceView::handleArrow(int key, bool shift)
{
    const bool up = key == Qt::Key_Up, down = key == Qt::Key_Down, left = key == Qt::Key_Left;
    if (shift) {
        if (up || down) {
            setWindowLevel({windowLevel_.window, windowLevel_.level + (up ? 10 : -10)});
        } else {
            setWindowLevel({left ? windowLevel_.window / 1.25 : windowLevel_.window * 1.25, windowLevel_.level});
        }
    } else if (isOrthogonal(orientation_)) {
        moveCrosshair(up || down ? 0 : (left ? -1 : 1), up ? 1 : (down ? -1 : 0));
    } else if (up || down) {
        scrollSlices(up ? 1 : -1);
    } else {
        setWindowLevel({left ? windowLevel_.window / 1.25 : windowLevel_.window * 1.25, windowLevel_.level});
    }
}

void SliceView::keyPressEvent(QKeyEvent* event)
{
    if (!handlesKey(event)) {
        VtkView::keyPressEvent(event);
        return;
    }
    const bool shift = event->modifiers() & Qt::ShiftModifier;
    switch (event->key()) {
    case Qt::Key_PageUp: scrollSlices(1); break;
    case Qt::Key_PageDown: scrollSlices(-1); break;
    case Qt::Key_Return:
    case Qt::Key_Enter: pickAtCrosshair(shift); break;
    case Qt::Key_Up:
    case Qt::Key_Down:
    case Qt::Key_Left:
    case Qt::Key_Right: handleArrow(event->key(), shift); break;
    case Qt::Key_O: setOverlaysVisible(!overlaysVisible_); break;
    default: setWindowLevel(kWindowLevelPresets[static_cast<std::size_t>(event->key() - Qt::Key_1)].windowLevel);
    }
    event->accept();
}

} // namespace ns::ui
