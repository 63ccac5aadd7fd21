#include "ui/slave_scene.hpp"

#include "core/kinematics/slave_kinematics.hpp"
#include "ui/scene_geometry.hpp"

#include <QCoreApplication>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vtkActor.h>
#include <vtkActorCollection.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkMatrix4x4.h>
#include <vtkOutlineSource.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkTextRenderer.h>

namespace ns::ui {

namespace {

constexpr double kMm = 1e3; // scene units per metre

const Vec3 kBaseColour{0.58, 0.60, 0.65};
const Vec3 kTopColour{0.42, 0.58, 0.80};
const Vec3 kBarrelColour{0.30, 0.32, 0.37};
const Vec3 kRodColour{0.82, 0.84, 0.88};
const Vec3 kWarnColour{0.98, 0.45, 0.10};
const Vec3 kNeedleColour{0.93, 0.93, 0.96};
const Vec3 kTipColour{1.00, 0.85, 0.20};
const Vec3 kSkinColour{0.93, 0.74, 0.62};
const Vec3 kGelColour{0.62, 0.80, 0.94};
const Vec3 kPlanColour{0.20, 0.90, 0.35};
const Vec3 kTrailColour{1.00, 0.55, 0.10};
const Vec3 kAlmondColour{0.62, 0.34, 0.10};
const Vec3 kExtensionColour{0.35, 0.85, 1.00};

/// `count` points (doubles) at the origin, moved at every update.
vtkSmartPointer<vtkPoints> zeroPoints(int count)
{
    auto points = vtkSmartPointer<vtkPoints>::New();
    points->SetDataTypeToDouble();
    points->SetNumberOfPoints(count);
    for (int i = 0; i < count; ++i)
        points->SetPoint(i, 0, 0, 0);
    return points;
}

/// A flat (unlit) line actor over `points` and `lines`, hidden until its first update; `data`
/// receives its poly data.
vtkSmartPointer<vtkActor> lineActor(vtkPoints* points, vtkCellArray* lines, vtkSmartPointer<vtkPolyData>& data,
                                    const Vec3& rgb, double width)
{
    data = vtkSmartPointer<vtkPolyData>::New();
    data->SetPoints(points);
    data->SetLines(lines);
    auto actor = scene::makeActor(data, rgb);
    actor->GetProperty()->SetLineWidth(width);
    actor->GetProperty()->LightingOff();
    actor->SetVisibility(false);
    return actor;
}

constexpr int kExtensionDashes = 80; ///< 3 mm dashes every 5 mm: up to 400 mm
constexpr double kLabelGap = 3.0;    ///< px between two leg labels on screen

/// A light font size for a view width: 15 px text needs about 600 px for the overlay's longest line.
int fontFor(int width, int largest, int smallest)
{
    return std::clamp(width / 42, smallest, largest);
}

/// A text's size on screen (px) with its property, before it is rendered.
std::array<double, 2> textSize(vtkTextActor* text, int dpi)
{
    int bb[4] = {0, -1, 0, -1};
    const char* input = text->GetInput();
    if (!input || !*input) return {0, 0};
    vtkTextRenderer* r = vtkTextRenderer::GetInstance();
    if (!r || !r->GetBoundingBox(text->GetTextProperty(), vtkStdString(input), bb, dpi)) return {0, 0};
    return {static_cast<double>(bb[1] - bb[0] + 1) + 2, static_cast<double>(bb[3] - bb[2] + 1) + 2}; // + shadow
}

std::string translated(const char* text)
{
    return QCoreApplication::translate("ns::ui::SlaveScene", text).toStdString();
}

SlavePose poseOf(const SlaveViewState& s)
{
    return SlavePose{s.mu, s.plateDistance};
}

Mat3 rotationOf(const SlaveViewState& s)
{
    return eulerXyz(s.mu);
}

/// Base plate on the skin (z from 0 up), the ball joint at the RCM, U joints at b_i.
vtkSmartPointer<vtkActor> basePlateActor(const SlaveGeometry& geometry)
{
    using namespace scene;
    auto placed = vtkSmartPointer<vtkPolyData>::New();
    const double outer = geometry.baseRadius * kMm + 10.0;
    placed->DeepCopy(annulus(9.0, outer, 4.0, segmentsFor(outer, kSlaveViewMmPerPixel)));
    for (vtkIdType i = 0; i < placed->GetNumberOfPoints(); ++i) {
        double p[3];
        placed->GetPoint(i, p);
        p[2] += 2.0;
        placed->GetPoints()->SetPoint(i, p);
    }
    // The RCM's ball is in the close-up; the U joints are seen in the main view only.
    auto assembly = merge({placed, sphere(Vec3::Zero(), 5.5, sphereResolutionFor(5.5, kCloseUpMmPerPixel))});
    for (const Vec3& b : geometry.baseJoints)
        assembly = merge({assembly, sphere(b * kMm, 4.5, sphereResolutionFor(4.5, kSlaveViewMmPerPixel))});
    return makeActor(assembly, kBaseColour);
}

/// Top plate (its own frame: centre at the origin, normal z) with S joints at t_i and the upper
/// sleeve of the central PS leg (the needle guide).
vtkSmartPointer<vtkActor> topPlateActor(const SlaveGeometry& geometry)
{
    using namespace scene;
    const double outer = geometry.topRadius * kMm + 8.0;
    auto assembly = merge({annulus(3.5, outer, 4.0, segmentsFor(outer, kSlaveViewMmPerPixel)),
                           cylinderZ(3.4, -34.0, 14.0, segmentsFor(3.4, kSlaveViewMmPerPixel))});
    for (const Vec3& t : geometry.topJoints)
        assembly = merge({assembly, sphere(t * kMm, 3.6, sphereResolutionFor(3.6, kSlaveViewMmPerPixel))});
    return makeActor(assembly, kTopColour);
}

/// The phantom's layers (deepest first) and its outline, tinted glass drawn in the opaque pass.
std::vector<vtkSmartPointer<vtkActor>> phantomGlass(const PhantomGeometry& phantom)
{
    using namespace scene;
    std::vector<vtkSmartPointer<vtkActor>> glass;
    const double hw = phantom.halfWidth * kMm;
    const Vec3 e = phantom.entryPoint * kMm;
    double top = e.z();
    for (std::size_t i = 0; i < phantom.layers.size(); ++i) {
        const double bottom = top - phantom.layers[i].thickness * kMm;
        const bool skin = i == 0 && phantom.layers.size() > 1;
        auto layer = makeActor(box(Vec3(e.x() - hw, e.y() - hw, bottom), Vec3(e.x() + hw, e.y() + hw, top)),
                               skin ? kSkinColour : kGelColour, skin ? 0.30 : 0.12);
        layer->GetProperty()->BackfaceCullingOn();
        layer->GetProperty()->SetSpecular(0.05);
        layer->ForceOpaqueOn();
        glass.insert(glass.begin(), layer); // deepest first
        top = bottom;
    }
    auto outline = vtkSmartPointer<vtkOutlineSource>::New();
    outline->SetBounds(e.x() - hw, e.x() + hw, e.y() - hw, e.y() + hw, phantom.bottom() * kMm, e.z());
    outline->Update();
    auto outlineActor = makeActor(outline->GetOutput(), Vec3(0.70, 0.80, 0.90), 0.6);
    outlineActor->GetProperty()->LightingOff();
    outlineActor->ForceOpaqueOn();
    glass.push_back(outlineActor);
    return glass;
}

/// The target structure: the phantom's ellipsoid (hidden when the phantom has none).
vtkSmartPointer<vtkActor> targetActor(const PhantomGeometry& phantom)
{
    // A unit sphere scaled to the semi-axes: its facets are as fine as the largest axis needs.
    const double largest = std::max(1.0, phantom.targetSemiAxes.maxCoeff() * kMm);
    auto target = scene::makeActor(
        scene::sphere(Vec3::Zero(), 1.0, scene::sphereResolutionFor(largest, scene::kCloseUpMmPerPixel)),
        kAlmondColour);
    target->GetProperty()->SetSpecular(0.05);
    scene::setEllipsoid(target->GetUserMatrix(), phantom.targetCentre * kMm, phantom.targetSemiAxes * kMm);
    target->SetVisibility(phantom.hasTarget);
    return target;
}

/// Entry point: a ring on the skin around the RCM.
vtkSmartPointer<vtkActor> entryRingActor(const PhantomGeometry& phantom)
{
    auto ring = scene::makeActor(scene::annulus(5.8, 7.6, 0.4, scene::segmentsFor(7.6, scene::kCloseUpMmPerPixel)),
                                 kPlanColour);
    scene::setPose(ring->GetUserMatrix(), Mat3::Identity(), phantom.entryPoint * kMm + Vec3(0, 0, 0.25));
    ring->GetProperty()->LightingOff();
    return ring;
}

/// The overlay text, top left.
vtkSmartPointer<vtkTextActor> overlayTextActor()
{
    auto info = vtkSmartPointer<vtkTextActor>::New();
    info->GetTextProperty()->SetFontSize(15);
    info->GetTextProperty()->SetColor(0.95, 0.96, 0.98);
    info->GetTextProperty()->ShadowOn();
    info->GetTextProperty()->SetVerticalJustificationToTop();
    info->GetTextProperty()->SetLineSpacing(1.25);
    info->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    info->SetPosition(0.015, 0.975);
    return info;
}

/// The close-up shows the main view's 3D actors (not the texts) through its own camera.
void showActorsInCloseUp(vtkRenderer* main, vtkRenderer* closeUp)
{
    vtkActorCollection* actors = main->GetActors();
    actors->InitTraversal();
    while (vtkActor* a = actors->GetNextActor())
        closeUp->AddActor(a);
    auto caption = vtkSmartPointer<vtkTextActor>::New();
    caption->SetInput(translated("Close-up along the plan").c_str());
    caption->GetTextProperty()->SetFontSize(12);
    caption->GetTextProperty()->SetColor(0.80, 0.83, 0.88);
    caption->GetTextProperty()->SetVerticalJustificationToTop();
    caption->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    caption->SetPosition(0.03, 0.96);
    closeUp->AddActor2D(caption);
}

/// A leg's length label: a 2D text anchored at a world point (not a 3D billboard), so there is no
/// translucent pass at all and VTK skips its order-independent translucency buffers and composite.
vtkSmartPointer<vtkTextActor> legLabelActor()
{
    auto label = vtkSmartPointer<vtkTextActor>::New();
    label->GetPositionCoordinate()->SetCoordinateSystemToViewport(); // laid out per render
    label->GetTextProperty()->SetFontSize(12);
    label->GetTextProperty()->SetColor(0.92, 0.93, 0.96);
    label->GetTextProperty()->ShadowOn();
    label->GetTextProperty()->SetJustificationToCentered();
    label->GetTextProperty()->SetVerticalJustificationToCentered();
    return label;
}

} // namespace

Vec3 SlaveScene::targetColour()
{
    return kAlmondColour;
}

Vec3 SlaveScene::extensionColour()
{
    return kExtensionColour;
}

std::vector<SlaveScene::LegendEntry> SlaveScene::legend()
{
    return {
        {kAlmondColour, translated("target structure (lesion)")},
        {kPlanColour, translated("plan: entry ring, planned path (dashed), planned target")},
        {kExtensionColour, translated("needle's line to the target depth (dashed)")},
        {kTipColour, translated("needle tip")},
        {kTrailColour, translated("tip trajectory")},
        {kWarnColour, translated("leg at its stroke limit")},
    };
}

SlaveScene::SlaveScene(const SlaveGeometry& geometry, const PhantomGeometry& phantom)
    : geometry_(geometry), phantom_(phantom)
{
    geometry_.finalize();
    renderer_ = vtkSmartPointer<vtkRenderer>::New();
    scene::setBackground(renderer_);
    scene::addLights(renderer_);

    fmtDistance_ = translated("Tip to target %.1f mm\noff-axis %.1f mm, %.1f mm to go");
    fmtNoTarget_ = translated("No target set");
    fmtDepth_ = translated("Depth %.1f mm");
    fmtTilt_ = translated("Tilt %.1f\xc2\xb0  roll %.1f\xc2\xb0  plate %.1f mm");
    fmtLeg_ = translated("L%d %.1f mm");

    closeUp_ = vtkSmartPointer<vtkRenderer>::New();
    // A corner inset (a quarter of the width, under a third of the height): most of the phantom
    // stays in sight in the main view.
    closeUp_->SetViewport(kCloseUpViewport[0], kCloseUpViewport[1], kCloseUpViewport[2], kCloseUpViewport[3]);
    closeUp_->SetBackground(0.06, 0.07, 0.09);
    scene::addLights(closeUp_);

    trailRing_.assign(kTrailCapacity, Vec3::Zero());
    buildStatic();
    resetCamera();
    update(SlaveViewState{});
    renderObserver_ = renderer_->AddObserver(vtkCommand::StartEvent, this, &SlaveScene::onRenderStart);
}

SlaveScene::~SlaveScene()
{
    renderer_->RemoveObserver(renderObserver_); // the view may keep the renderer a while longer
}

vtkRenderer* SlaveScene::renderer() const
{
    return renderer_.Get();
}
void SlaveScene::setSmoothEdges(bool on)
{
    renderer_->SetUseFXAA(on);
    closeUp_->SetUseFXAA(on);
}

vtkRenderer* SlaveScene::closeUpRenderer() const
{
    return closeUp_.Get();
}

void SlaveScene::buildStatic()
{
    addRobotActors();
    // Phantom: layers stacked below the entry point; only front faces so one layer of tint. The
    // layers are tinted glass, but drawn in the opaque pass with blending (ForceOpaque) after
    // everything inside them, the deepest layer first: one sorted pass instead of VTK's
    // order-independent translucency (float buffers and a full-view composite per renderer,
    // about a fifth of the frame with software OpenGL). Added to the renderer last, below.
    const std::vector<vtkSmartPointer<vtkActor>> glass = phantomGlass(phantom_);
    target_ = targetActor(phantom_);
    renderer_->AddActor(target_);
    renderer_->AddActor(entryRingActor(phantom_));
    addPlanActors();
    addTrailActor();
    buildExtension();
    for (const auto& a : glass)
        renderer_->AddActor(a); // after everything they may cover

    info_ = overlayTextActor();
    renderer_->AddActor2D(info_);
    showActorsInCloseUp(renderer_, closeUp_);
    for (auto& label : legLabels_) {
        label = legLabelActor();
        renderer_->AddActor2D(label);
    }
    buildOverlays();
}

void SlaveScene::addRobotActors()
{
    using namespace scene;
    renderer_->AddActor(basePlateActor(geometry_));
    topPlate_ = topPlateActor(geometry_);
    renderer_->AddActor(topPlate_);
    lowerGuide_ = makeActor(cylinderZ(2.5, 4.0, 42.0, segmentsFor(2.5, kCloseUpMmPerPixel)),
                            kBarrelColour); // needle frame, from the ball up
    renderer_->AddActor(lowerGuide_);
    auto unit = unitCylinderZ(20);
    for (int i = 0; i < 4; ++i) {
        barrels_[i] = makeActor(unit, kBarrelColour);
        rods_[i] = makeActor(unit, kRodColour);
        renderer_->AddActor(barrels_[i]);
        renderer_->AddActor(rods_[i]);
    }
    needle_ = makeActor(unit, kNeedleColour);
    needle_->GetProperty()->SetSpecular(0.8);
    renderer_->AddActor(needle_);
    tip_ = makeActor(sphere(Vec3::Zero(), 1.4, sphereResolutionFor(1.4, kCloseUpMmPerPixel)), kTipColour);
    renderer_->AddActor(tip_);
    carriage_ = makeActor(box(Vec3(-7, -7, 0), Vec3(7, 7, 12)), Vec3(0.25, 0.27, 0.31));
    renderer_->AddActor(carriage_);
}

void SlaveScene::addPlanActors()
{
    // Planned line (dashed, rebuilt only when the target changes) and the planned target.
    plannedLineData_ = vtkSmartPointer<vtkPolyData>::New();
    plannedLine_ = scene::makeActor(plannedLineData_, kPlanColour);
    plannedLine_->GetProperty()->SetLineWidth(2.5);
    plannedLine_->GetProperty()->LightingOff();
    renderer_->AddActor(plannedLine_);
    plannedTarget_ = scene::makeActor(
        scene::sphere(Vec3::Zero(), 1.6, scene::sphereResolutionFor(1.6, scene::kCloseUpMmPerPixel)), kPlanColour);
    renderer_->AddActor(plannedTarget_);
}

void SlaveScene::addTrailActor()
{
    // Tip trajectory: a fixed polyline over kTrailCapacity points; unused points repeat the newest.
    trailPoints_ = zeroPoints(kTrailCapacity);
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    lines->InsertNextCell(kTrailCapacity);
    for (int i = 0; i < kTrailCapacity; ++i)
        lines->InsertCellPoint(i);
    trail_ = lineActor(trailPoints_, lines, trailData_, kTrailColour, 3.0);
    renderer_->AddActor(trail_);
}

void SlaveScene::buildExtension()
{
    // A fixed set of dashes (two points each) moved at every update; unused ones collapse.
    extensionPoints_ = zeroPoints(2 * kExtensionDashes);
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    for (int i = 0; i < kExtensionDashes; ++i) {
        const vtkIdType ids[2] = {2 * i, 2 * i + 1};
        lines->InsertNextCell(2, ids);
    }
    extension_ = lineActor(extensionPoints_, lines, extensionData_, kExtensionColour, 2.0);
    renderer_->AddActor(extension_);
}

void SlaveScene::setExtension(const Vec3& tipMm, const Vec3& endMm, bool visible)
{
    extensionStart_ = tipMm;
    extensionEnd_ = endMm;
    extension_->SetVisibility(visible);
    if (!visible) return;
    const Vec3 d = endMm - tipMm;
    const double length = d.norm();
    const Vec3 u = length > 1e-9 ? Vec3(d / length) : Vec3::UnitZ();
    for (int i = 0; i < kExtensionDashes; ++i) {
        const double s0 = std::min(5.0 * i, length), s1 = std::min(5.0 * i + 3.0, length);
        const Vec3 a = tipMm + s0 * u, b = tipMm + s1 * u;
        extensionPoints_->SetPoint(2 * i, a.x(), a.y(), a.z());
        extensionPoints_->SetPoint(2 * i + 1, b.x(), b.y(), b.z());
    }
    extensionPoints_->Modified();
}

bool SlaveScene::extensionVisible() const
{
    return extension_->GetVisibility() != 0;
}

void SlaveScene::buildOverlays()
{
    // The legend: a coloured swatch and its meaning per row, bottom left (placed per render).
    for (const LegendEntry& e : legend()) {
        auto swatch = vtkSmartPointer<vtkTextActor>::New();
        swatch->SetInput("\xe2\x80\x94\xe2\x80\x94"); // a short thick line in the colour
        swatch->GetTextProperty()->SetColor(e.colour.x(), e.colour.y(), e.colour.z());
        swatch->GetTextProperty()->BoldOn();
        auto label = vtkSmartPointer<vtkTextActor>::New();
        label->SetInput(e.text.c_str());
        label->GetTextProperty()->SetColor(0.88, 0.90, 0.93);
        for (vtkTextActor* a : {swatch.Get(), label.Get()}) {
            a->GetPositionCoordinate()->SetCoordinateSystemToViewport();
            a->GetTextProperty()->SetBackgroundColor(0.05, 0.06, 0.08);
            a->GetTextProperty()->SetBackgroundOpacity(0.55);
            renderer_->AddActor2D(a);
        }
        legendSwatches_.push_back(swatch);
        legendTexts_.push_back(label);
    }
    info_->GetTextProperty()->SetBackgroundColor(0.05, 0.06, 0.08);
    info_->GetTextProperty()->SetBackgroundOpacity(0.45);
}

std::array<vtkTextActor*, 4> SlaveScene::legLabelActors() const
{
    return {legLabels_[0].Get(), legLabels_[1].Get(), legLabels_[2].Get(), legLabels_[3].Get()};
}

std::vector<vtkTextActor*> SlaveScene::legendActors() const
{
    std::vector<vtkTextActor*> out;
    for (std::size_t i = 0; i < legendTexts_.size(); ++i) {
        out.push_back(legendSwatches_[i].Get());
        out.push_back(legendTexts_[i].Get());
    }
    return out;
}

void SlaveScene::onRenderStart(vtkObject*, unsigned long, void*)
{
    const int* size = renderer_->GetSize();
    const int width = size[0], height = size[1];
    if (width != laidOutWidth_) {
        laidOutWidth_ = width;
        info_->GetTextProperty()->SetFontSize(fontFor(width, 15, 10));
        const int legend = std::clamp(width / 56, 9, 12);
        for (auto& l : legLabels_)
            l->GetTextProperty()->SetFontSize(std::clamp(width / 52, 9, 12));
        const double row = legend + 5.0;
        const int n = static_cast<int>(legendTexts_.size());
        for (int i = 0; i < n; ++i) {
            const double y = 6 + (n - 1 - i) * row;
            legendSwatches_[i]->GetTextProperty()->SetFontSize(legend);
            legendTexts_[i]->GetTextProperty()->SetFontSize(legend);
            legendSwatches_[i]->SetPosition(6, y);
            legendTexts_[i]->SetPosition(6 + 2.6 * legend, y);
        }
    }
    (void)height;
    layoutLegLabels();
}

void SlaveScene::layoutLegLabels()
{
    // Each label at its anchor's screen point, then pushed apart vertically where two overlap
    // (from the default camera L2 and L4 are one behind the other); the overlay text is a fixed
    // obstacle.
    vtkRenderWindow* window = renderer_->GetRenderWindow();
    const int dpi = window ? window->GetDPI() : 72;
    const int* size = renderer_->GetSize();
    struct Box {
        double x, y, w, h;
        bool fixed;
    };
    std::array<Box, 5> boxes{};
    for (int i = 0; i < 4; ++i) {
        renderer_->SetWorldPoint(legAnchors_[i].x(), legAnchors_[i].y(), legAnchors_[i].z(), 1.0);
        renderer_->WorldToDisplay();
        double d[3];
        renderer_->GetDisplayPoint(d);
        const auto s = textSize(legLabels_[i], dpi);
        boxes[i] = Box{d[0], d[1], s[0], s[1], false};
    }
    const auto info = textSize(info_, dpi);
    boxes[4] = Box{0.015 * size[0] + info[0] / 2, 0.975 * size[1] - info[1] / 2, info[0], info[1], true};
    for (int pass = 0; pass < 24; ++pass) {
        bool moved = false;
        for (std::size_t i = 0; i < boxes.size(); ++i) {
            for (std::size_t j = i + 1; j < boxes.size(); ++j) {
                Box &a = boxes[i], &b = boxes[j];
                const double needX = (a.w + b.w) / 2 + kLabelGap - std::abs(a.x - b.x);
                const double needY = (a.h + b.h) / 2 + kLabelGap - std::abs(a.y - b.y);
                if (needX <= 0 || needY <= 0) continue;
                const bool aUp = a.y > b.y || (a.y == b.y && i < j);
                const double sa = b.fixed ? needY + 0.5 : a.fixed ? 0.0 : needY / 2 + 0.5;
                const double sb = a.fixed ? needY + 0.5 : b.fixed ? 0.0 : needY / 2 + 0.5;
                a.y += aUp ? sa : -sa;
                b.y += aUp ? -sb : sb;
                moved = true;
            }
        }
        if (!moved) break;
    }
    for (int i = 0; i < 4; ++i)
        legLabels_[i]->SetPosition(boxes[i].x, boxes[i].y);
}

void SlaveScene::resetCamera()
{
    vtkCamera* camera = renderer_->GetActiveCamera();
    camera->SetFocalPoint(0.0, 0.0, 10.0);
    camera->SetPosition(250.0, -310.0, 66.0);
    camera->SetViewUp(0.0, 0.0, 1.0);
    camera->SetViewAngle(30.0);
    renderer_->ResetCameraClippingRange(-150, 150, -150, 150, -120, 260);
    aimCloseUp();
}

void SlaveScene::aimCloseUp()
{
    // From the side, level with the middle of the plan, far enough to see entry and target.
    const Vec3 entry = phantom_.entryPoint * kMm;
    const Vec3 goal = plannedVisible_ ? plannedTargetMm_ : entry + Vec3(0, 0, -40.0);
    const Vec3 centre = 0.5 * (entry + goal);
    const double span = std::max(30.0, (goal - entry).norm() + 22.0);
    const Vec3 direction = Vec3(0.62, -0.78, 0.10).normalized();
    const Vec3 eye = centre + direction * (span / (2.0 * std::tan(deg2rad(15.0))));
    vtkCamera* camera = closeUp_->GetActiveCamera();
    camera->SetFocalPoint(centre.x(), centre.y(), centre.z());
    camera->SetPosition(eye.x(), eye.y(), eye.z());
    camera->SetViewUp(0.0, 0.0, 1.0);
    camera->SetViewAngle(30.0);
    closeUp_->ResetCameraClippingRange(-150, 150, -150, 150, -120, 260);
}

void SlaveScene::setPlannedLine(const Vec3& entryMm, const Vec3& targetMm, bool visible)
{
    plannedVisible_ = visible;
    plannedTargetMm_ = targetMm;
    plannedLine_->SetVisibility(visible);
    plannedTarget_->SetVisibility(visible);
    if (!visible) {
        aimCloseUp();
        return;
    }
    scene::setPose(plannedTarget_->GetUserMatrix(), Mat3::Identity(), targetMm);
    // Dashes of 3 mm with 2 mm gaps (core profile GL has no line stipple).
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    const Vec3 d = targetMm - entryMm;
    const double length = d.norm();
    const Vec3 u = length > 1e-9 ? Vec3(d / length) : Vec3::UnitZ();
    for (double s = 0; s < length; s += 5.0) {
        const Vec3 a = entryMm + s * u;
        const Vec3 b = entryMm + std::min(s + 3.0, length) * u;
        const vtkIdType ids[2] = {points->InsertNextPoint(a.data()), points->InsertNextPoint(b.data())};
        lines->InsertNextCell(2, ids);
    }
    plannedLineData_->SetPoints(points);
    plannedLineData_->SetLines(lines);
    plannedLineData_->Modified();
    aimCloseUp();
}

void SlaveScene::clearTrajectory()
{
    trailHead_ = 0;
    trailCount_ = 0;
    trailDirty_ = false;
    trail_->SetVisibility(false);
}

void SlaveScene::appendTrajectory(const Vec3& tip)
{
    appendTrail(tip * kMm);
}

void SlaveScene::appendTrail(const Vec3& tipMm)
{
    if (trailCount_ > 0) {
        const Vec3& newest = trailRing_[(trailHead_ + trailCount_ - 1) % kTrailCapacity];
        if ((tipMm - newest).norm() < kTrailSpacing * kMm) return;
    }
    if (trailCount_ < kTrailCapacity) {
        trailRing_[(trailHead_ + trailCount_) % kTrailCapacity] = tipMm;
        ++trailCount_;
    } else {
        trailRing_[trailHead_] = tipMm; // overwrite the oldest
        trailHead_ = (trailHead_ + 1) % kTrailCapacity;
    }
    trailDirty_ = true;
}

void SlaveScene::flushTrail()
{
    if (!trailDirty_) return;
    trailDirty_ = false;
    // Oldest to newest, then the newest repeated (zero-length segments draw nothing).
    for (int i = 0; i < kTrailCapacity && trailCount_ > 0; ++i) {
        const Vec3& p = trailRing_[(trailHead_ + std::min(i, trailCount_ - 1)) % kTrailCapacity];
        trailPoints_->SetPoint(i, p.x(), p.y(), p.z());
    }
    trailPoints_->Modified();
    trail_->SetVisibility(trailCount_ > 1);
}

void SlaveScene::update(const SlaveViewState& state)
{
    const SlavePose pose = poseOf(state);
    const Mat3 r = rotationOf(state);
    const Vec3 axis = r.col(2);

    // Top plate and guide.
    scene::setPose(topPlate_->GetUserMatrix(), r, pose.d * kMm * axis);
    scene::setPose(lowerGuide_->GetUserMatrix(), r, Vec3::Zero());
    const bool labelChanged = moveLegs(state, pose);
    const Vec3 tip = moveNeedle(state, pose, r);
    updatePlanAndTrail(state, tip, axis);
    writeOverlayText(state, tip, axis);
    refreshTexts(labelChanged);
}

bool SlaveScene::moveLegs(const SlaveViewState& state, const SlavePose& pose)
{
    // Legs: barrel from the base joint, rod to the top joint.
    bool labelChanged = false;
    for (int i = 0; i < 4; ++i) {
        const Vec3 b = geometry_.baseJoints[i] * kMm;
        const Vec3 t = topJointWorld(geometry_, pose, i) * kMm;
        const Vec3 d = t - b;
        const double length = d.norm();
        const Vec3 u = length > 1e-9 ? Vec3(d / length) : Vec3::UnitZ();
        scene::setSegment(barrels_[i]->GetUserMatrix(), b, b + std::min(38.0, 0.6 * length) * u, 4.6);
        scene::setSegment(rods_[i]->GetUserMatrix(), b, t, 2.4);
        const bool warn = (state.legLimitMask >> i) & 1u;
        const Vec3& c = warn ? kWarnColour : kRodColour;
        rods_[i]->GetProperty()->SetColor(c.x(), c.y(), c.z());

        const double shown = state.legLength[i] > 0 ? state.legLength[i] * kMm : length;
        std::snprintf(legBuffers_[i].data(), legBuffers_[i].size(), fmtLeg_.c_str(), i + 1, shown);
        labelChanged = labelChanged || std::strcmp(legLabels_[i]->GetInput() ? legLabels_[i]->GetInput() : "",
                                                   legBuffers_[i].data()) != 0;
        // Label beside the leg's middle, pushed outwards from the axis.
        Vec3 mid = 0.5 * (b + t);
        Vec3 out(mid.x(), mid.y(), 0.0);
        out = out.norm() > 1e-9 ? Vec3(out.normalized()) : Vec3::UnitX();
        mid += 24.0 * out;
        legAnchors_[i] = mid; // on screen before each render (layoutLegLabels)
    }
    return labelChanged;
}

Vec3 SlaveScene::moveNeedle(const SlaveViewState& state, const SlavePose& pose, const Mat3& r)
{
    // Needle: tip at -depth R z, a fixed length behind it; the carriage holds its end.
    const double totalLength = (geometry_.plateDistanceNominal + geometry_.needleStroke) * kMm + 10.0;
    const Vec3 tip = needleTip(pose, state.needleDepth) * kMm;
    const Vec3 tail = tip + totalLength * r.col(2);
    scene::setSegment(needle_->GetUserMatrix(), tip, tail, 0.65);
    scene::setPose(tip_->GetUserMatrix(), Mat3::Identity(), tip);
    scene::setPose(carriage_->GetUserMatrix(), r, tail);
    return tip;
}

void SlaveScene::updatePlanAndTrail(const SlaveViewState& state, const Vec3& tipMm, const Vec3& axis)
{
    const Vec3 entry = phantom_.entryPoint * kMm;
    const Vec3 targetMm = state.target * kMm;
    if (state.targetSet != plannedVisible_ || (state.targetSet && (targetMm - plannedTargetMm_).norm() > 1e-6)) {
        setPlannedLine(entry, targetMm, state.targetSet);
    }
    if (!haveEpoch_ || state.trajectoryEpoch != trailEpoch_) {
        clearTrajectory();
        trailEpoch_ = state.trajectoryEpoch;
        haveEpoch_ = true;
    }
    if (state.needleDepth > 0) appendTrail(tipMm);
    flushTrail();
    // The needle's current line, from the tip to the target's depth (where the plan ends).
    const double targetDepthMm = state.targetSet ? state.target.dot(-axis) * kMm : 0.0;
    setExtension(tipMm, targetDepthMm * -axis, state.targetSet && targetDepthMm > state.needleDepth * kMm + 0.5);
}

void SlaveScene::writeOverlayText(const SlaveViewState& state, const Vec3& tipMm, const Vec3& axis)
{
    char line1[192], line2[96], line3[128];
    if (state.targetSet) {
        const Vec3 toTarget = state.target - tipMm / kMm;
        const Vec3 down = -axis;
        const double offAxis = (state.target.cross(down)).norm();
        const double ahead = state.target.dot(down) - state.needleDepth;
        std::snprintf(line1, sizeof line1, fmtDistance_.c_str(), toTarget.norm() * kMm, offAxis * kMm, ahead * kMm);
    } else {
        std::snprintf(line1, sizeof line1, "%s", fmtNoTarget_.c_str());
    }
    std::snprintf(line2, sizeof line2, fmtDepth_.c_str(), state.needleDepth * kMm);
    std::snprintf(line3, sizeof line3, fmtTilt_.c_str(), rad2deg(tiltOf(state.mu)), rad2deg(state.mu.z()),
                  state.plateDistance * kMm);
    char text[sizeof infoBuffer_];
    std::snprintf(text, sizeof text, "%s\n%s\n%s", line1, line2, line3);
    if (std::strcmp(text, infoBuffer_) != 0) std::memcpy(infoBuffer_, text, sizeof infoBuffer_);
}

void SlaveScene::refreshTexts(bool labelChanged)
{
    const bool infoChanged = std::strcmp(info_->GetInput() ? info_->GetInput() : "", infoBuffer_) != 0;
    if (!infoChanged && !labelChanged) {
        textRefresh_.settle();
    } else if (textRefresh_.allow()) {
        if (infoChanged) info_->SetInput(infoBuffer_);
        for (int i = 0; i < 4; ++i)
            if (std::strcmp(legLabels_[i]->GetInput() ? legLabels_[i]->GetInput() : "", legBuffers_[i].data()) != 0)
                legLabels_[i]->SetInput(legBuffers_[i].data());
    }
}

vtkTextActor* SlaveScene::infoActor() const
{
    return info_.Get();
}

std::string SlaveScene::overlayText() const
{
    return infoBuffer_;
}

std::string SlaveScene::shownOverlayText() const
{
    return info_->GetInput() ? info_->GetInput() : "";
}

} // namespace ns::ui
