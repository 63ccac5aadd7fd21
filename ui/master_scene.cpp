#include "ui/master_scene.hpp"

#include "ui/scene_geometry.hpp"

#include <QCoreApplication>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <vtkActor.h>
#include <vtkCallbackCommand.h>
#include <vtkCamera.h>
#include <vtkMatrix4x4.h>
#include <vtkPolyData.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>

namespace ns::ui {

namespace {

const std::array<Vec3, 4> kChainColours = {Vec3(0.86, 0.36, 0.36), Vec3(0.36, 0.72, 0.42), Vec3(0.38, 0.52, 0.92),
                                           Vec3(0.88, 0.72, 0.30)};
const Vec3 kBaseColour{0.34, 0.36, 0.41};
const Vec3 kRackColour{0.78, 0.80, 0.84};

std::string translated(const char* text)
{
    return QCoreApplication::translate("ns::ui::MasterScene", text).toStdString();
}

Vec3 s2Local(const MasterChainGeometry& c)
{
    return rotX(c.alpha12) * Vec3::UnitZ();
}
Vec3 s3Local(const MasterChainGeometry& c)
{
    return rotX(c.alpha23) * Vec3::UnitZ();
}

/// Segments around a round part of the master's radius r mm (level of detail: scene_geometry.hpp).
int around(double r)
{
    return scene::segmentsFor(r, scene::kMasterViewMmPerPixel);
}

/// Base: the four motors along S1, a ring joining them, a pedestal below the centre.
void addBaseActors(vtkRenderer* renderer, const MasterGeometry& geometry)
{
    using namespace scene;
    const double motorIn = 50.0, motorOut = 80.0;
    double ringHeight = 0, ringRadius = 0;
    for (int m = 0; m < 4; ++m) {
        const auto& c = geometry.chains[m];
        const Vec3 s1 = (rotZ(c.gamma01) * rotX(c.alpha01)).col(2);
        auto motor =
            merge({cylinderBetween(motorIn * s1, motorOut * s1, 10.0, around(10.0)),
                   cylinderBetween(motorOut * s1, (MasterScene::kProximalRadius - 4.0) * s1, 3.0, around(3.0))});
        renderer->AddActor(makeActor(motor, kBaseColour));
        ringHeight += motorIn * s1.z() / 4;
        ringRadius += motorIn * std::hypot(s1.x(), s1.y()) / 4;
    }
    auto footActor = makeActor(annulus(0.0, 85.0, 6.0, around(85.0)), kBaseColour);
    setPose(footActor->GetUserMatrix(), Mat3::Identity(), Vec3(0, 0, -123.0));
    renderer->AddActor(footActor);
    renderer->AddActor(makeActor(
        merge({circleTube(Vec3(0, 0, ringHeight), Vec3::UnitZ(), ringRadius, 4.0, around(ringRadius), around(4.0)),
               cylinderZ(9.0, -120.0, ringHeight - 4.0, around(9.0)),
               sphere(Vec3::Zero(), 3.5, sphereResolutionFor(3.5, kMasterViewMmPerPixel))}),
        kBaseColour));
    for (int m = 0; m < 4; ++m) {
        const Vec3 s1 = (rotZ(geometry.chains[m].gamma01) * rotX(geometry.chains[m].alpha01)).col(2);
        const Vec3 p = motorIn * s1;
        renderer->AddActor(makeActor(
            cylinderBetween(Vec3(0, 0, ringHeight), Vec3(p.x(), p.y(), ringHeight), 3.0, around(3.0)), kBaseColour));
    }
}

// Links in their own frames. Proximal: F1 = Rz(g01) Rx(a01) Rz(psi1), arc z -> Rx(a12) z, with
// the S1 hub and the S2 joint housing. Distal: F2 with z = S2, arc z -> Rx(a23) z and the S3
// joint housing.
vtkSmartPointer<vtkActor> proximalLinkActor(const MasterChainGeometry& c, const Vec3& colour)
{
    using namespace scene;
    const double rp = MasterScene::kProximalRadius, rd = MasterScene::kDistalRadius;
    const Vec3 z = Vec3::UnitZ();
    const Vec3 s2 = s2Local(c);
    return makeActor(merge({arcTube(z, s2, c.alpha12, rp, 4.5, around(4.5), kMasterViewMmPerPixel),
                            cylinderBetween((rp - 6.0) * z, (rp + 5.0) * z, 6.0, around(6.0)),
                            cylinderBetween((rp - 6.0) * s2, (rd + 6.0) * s2, 5.5, around(5.5))}),
                     colour);
}

vtkSmartPointer<vtkActor> distalLinkActor(const MasterChainGeometry& c, const Vec3& colour)
{
    using namespace scene;
    const double rd = MasterScene::kDistalRadius, rs = MasterScene::kPlatformRadius;
    const Vec3 s3 = s3Local(c);
    return makeActor(merge({arcTube(Vec3::UnitZ(), s3, c.alpha23, rd, 4.5, around(4.5), kMasterViewMmPerPixel),
                            cylinderBetween((rd - 5.0) * s3, (rs + 4.0) * s3, 5.5, around(5.5))}),
                     colour);
}

vtkSmartPointer<vtkTextActor> infoTextActor()
{
    auto info = vtkSmartPointer<vtkTextActor>::New();
    info->GetTextProperty()->SetFontSize(14);
    info->GetTextProperty()->SetColor(0.95, 0.96, 0.98);
    info->GetTextProperty()->ShadowOn();
    // Bottom left, beside the base: the handle's shaft reaches the top of the view at most poses.
    info->GetTextProperty()->SetVerticalJustificationToBottom();
    info->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    info->SetPosition(0.02, 0.03);
    // On a box: the handle's shaft may pass behind the text at some poses, the text stays readable.
    info->GetTextProperty()->SetBackgroundColor(0.05, 0.06, 0.08);
    info->GetTextProperty()->SetBackgroundOpacity(0.6);
    return info;
}

/// The encoder inconsistency warning, top left, hidden until the chains disagree.
vtkSmartPointer<vtkTextActor> warningTextActor(const std::string& text)
{
    auto warning = vtkSmartPointer<vtkTextActor>::New();
    warning->GetTextProperty()->SetFontSize(15);
    warning->GetTextProperty()->BoldOn();
    warning->GetTextProperty()->SetColor(1.0, 0.35, 0.25);
    warning->GetTextProperty()->ShadowOn();
    warning->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
    warning->GetTextProperty()->SetVerticalJustificationToTop();
    warning->SetPosition(0.02, 0.97);
    warning->SetInput(text.c_str());
    warning->SetVisibility(false);
    return warning;
}

} // namespace

MasterChainAxes masterChainAxes(const MasterChainGeometry& c, const Mat3& platform, double phi1)
{
    const Mat3 base = rotZ(c.gamma01) * rotX(c.alpha01);
    const Mat3 f1 = base * rotZ(phi1 + kPi / 2);
    MasterChainAxes a;
    a.s1 = base.col(2);
    a.s2 = f1 * s2Local(c);
    a.s3 = platform * rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
    a.s4 = platform.col(2);
    return a;
}

Vec3 MasterScene::stateColour(MasterHandleState state)
{
    switch (state) {
    case MasterHandleState::Free: return {0.62, 0.66, 0.74};
    case MasterHandleState::Held: return {0.22, 0.80, 0.36};
    case MasterHandleState::AtLimit: return {0.98, 0.42, 0.08};
    }
    return {0.5, 0.5, 0.5};
}

MasterScene::MasterScene(const MasterGeometry& geometry) : geometry_(geometry)
{
    renderer_ = vtkSmartPointer<vtkRenderer>::New();
    scene::setBackground(renderer_);
    scene::addLights(renderer_);

    fmtInfo_ = translated("Tilt %.1f\xc2\xb0  roll %.1f\xc2\xb0\nhandle %.1f mm  \xe2\x80\x94  %s");
    nameFree_ = translated("free");
    nameHeld_ = translated("held");
    nameLimit_ = translated("at a limit");
    textEncoder_ = translated("ENCODER INCONSISTENCY: the four chains disagree");
    buildStatic();
    resetCamera();
    update(MasterViewState{});
    renderObserver_ = renderer_->AddObserver(vtkCommand::StartEvent, this, &MasterScene::onRenderStart);
}

MasterScene::~MasterScene()
{
    renderer_->RemoveObserver(renderObserver_); // the view may keep the renderer a while longer
}

vtkRenderer* MasterScene::renderer() const
{
    return renderer_.Get();
}

void MasterScene::buildStatic()
{
    addBaseActors(renderer_, geometry_);
    for (int m = 0; m < 4; ++m) {
        proximal_[m] = proximalLinkActor(geometry_.chains[m], kChainColours[m]);
        renderer_->AddActor(proximal_[m]);
        distal_[m] = distalLinkActor(geometry_.chains[m], kChainColours[m] * 0.8);
        renderer_->AddActor(distal_[m]);
    }
    addPlatformActors();
    info_ = infoTextActor();
    renderer_->AddActor2D(info_);
    warning_ = warningTextActor(textEncoder_);
    renderer_->AddActor2D(warning_);
}

void MasterScene::addPlatformActors()
{
    using namespace scene;
    // Platform (frame R_o): a plate through the S3 joints with arms to each joint.
    double plateHeight = 0, plateRadius = 0;
    for (const auto& c : geometry_.chains) {
        plateHeight += kPlatformRadius * std::cos(c.alpha34) / 4;
        plateRadius += kPlatformRadius * std::sin(c.alpha34) / 4;
    }
    auto placed = vtkSmartPointer<vtkPolyData>::New();
    placed->DeepCopy(annulus(6.0, plateRadius + 8.0, 6.0, around(plateRadius + 8.0)));
    for (vtkIdType i = 0; i < placed->GetNumberOfPoints(); ++i) {
        double p[3];
        placed->GetPoint(i, p);
        p[2] += plateHeight;
        placed->GetPoints()->SetPoint(i, p);
    }
    auto platform = merge({placed});
    for (const auto& c : geometry_.chains) {
        const Vec3 s3 = rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
        platform =
            merge({platform, sphere(kPlatformRadius * s3, 7.0, sphereResolutionFor(7.0, kMasterViewMmPerPixel))});
    }
    platform_ = makeActor(platform, stateColour(MasterHandleState::Free));
    renderer_->AddActor(platform_);
    rackBase_ = plateHeight + 8.0;
    const double stroke = geometry_.handleStroke * 1e3;
    rackTop_ = rackBase_ + stroke + 40.0;
    rack_ = makeActor(cylinderZ(3.5, plateHeight, rackTop_, around(3.5)), kRackColour);
    renderer_->AddActor(rack_);
    handle_ = makeActor(merge({cylinderZ(10.0, 0.0, 34.0, around(10.0)),
                               sphere(Vec3(0, 0, 34.0), 10.0, sphereResolutionFor(10.0, kMasterViewMmPerPixel))}),
                        stateColour(MasterHandleState::Free));
    renderer_->AddActor(handle_);
}

void MasterScene::setSmoothEdges(bool on)
{
    renderer_->SetUseFXAA(on);
}

void MasterScene::onRenderStart(vtkObject*, unsigned long, void*)
{
    const int width = renderer_->GetSize()[0];
    if (width == laidOutWidth_) return;
    laidOutWidth_ = width;
    info_->GetTextProperty()->SetFontSize(std::clamp(width / 26, 10, 14));
    warning_->GetTextProperty()->SetFontSize(std::clamp(width / 26, 10, 15));
}

void MasterScene::resetCamera()
{
    vtkCamera* camera = renderer_->GetActiveCamera();
    camera->SetFocalPoint(0.0, 0.0, 95.0);
    camera->SetPosition(430.0, -480.0, 300.0);
    camera->SetViewUp(0.0, 0.0, 1.0);
    camera->SetViewAngle(30.0);
    renderer_->ResetCameraClippingRange(-250, 250, -250, 250, -150, 450);
}

void MasterScene::update(const MasterViewState& state)
{
    using namespace scene;
    const Mat3 platform = eulerXyz(state.mu);
    for (int m = 0; m < 4; ++m) {
        const auto& c = geometry_.chains[m];
        const Mat3 f1 = rotZ(c.gamma01) * rotX(c.alpha01) * rotZ(state.phi[m] + kPi / 2);
        setPose(proximal_[m]->GetUserMatrix(), f1, Vec3::Zero());
        const MasterChainAxes axes = masterChainAxes(c, platform, state.phi[m]);
        // F2: z along S2, S3 = F2 Rx(a23) z, i.e. y2 along (S2.S3) S2 - S3.
        Vec3 y = axes.s2.dot(axes.s3) * axes.s2 - axes.s3;
        Mat3 f2;
        if (y.norm() > 1e-9) {
            y.normalize();
            f2.col(2) = axes.s2;
            f2.col(1) = y;
            f2.col(0) = y.cross(axes.s2);
        } else {
            f2 = scene::frameWithZ(axes.s2);
        }
        setPose(distal_[m]->GetUserMatrix(), f2, Vec3::Zero());
    }
    setPose(platform_->GetUserMatrix(), platform, Vec3::Zero());
    setPose(rack_->GetUserMatrix(), platform, Vec3::Zero());
    shaftEnds_ = {Vec3::Zero(), platform.col(2) * rackTop_};
    const double handleMm = state.handlePosition * 1e3;
    setPose(handle_->GetUserMatrix(), platform, platform.col(2) * (rackBase_ + handleMm));

    if (!stateShown_ || state.state != shownState_) {
        const Vec3 c = stateColour(state.state);
        platform_->GetProperty()->SetColor(c.x(), c.y(), c.z());
        handle_->GetProperty()->SetColor(c.x(), c.y(), c.z());
        shownState_ = state.state;
        stateShown_ = true;
    }
    warning_->SetVisibility(state.encoderInconsistent);

    const std::string& name = state.state == MasterHandleState::Held      ? nameHeld_
                              : state.state == MasterHandleState::AtLimit ? nameLimit_
                                                                          : nameFree_;
    char text[sizeof infoBuffer_];
    std::snprintf(text, sizeof text, fmtInfo_.c_str(), rad2deg(tiltOf(state.mu)), rad2deg(state.mu.z()), handleMm,
                  name.c_str());
    if (std::strcmp(text, infoBuffer_) != 0) std::memcpy(infoBuffer_, text, sizeof infoBuffer_);
    if (std::strcmp(info_->GetInput() ? info_->GetInput() : "", infoBuffer_) == 0) {
        textRefresh_.settle();
    } else if (textRefresh_.allow()) {
        info_->SetInput(infoBuffer_);
    }
}

vtkTextActor* MasterScene::infoActor() const
{
    return info_.Get();
}

std::string MasterScene::overlayText() const
{
    return infoBuffer_;
}

} // namespace ns::ui
