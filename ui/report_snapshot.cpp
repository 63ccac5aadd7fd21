#include "ui/report_snapshot.hpp"

#include "core/config/json_reader.hpp"
#include "core/session/session_reader.hpp"
#include "core/session/session_summary.hpp"
#include "hardware/sim/tissue_model.hpp"
#include "ui/phantom_geometry.hpp"
#include "ui/slave_scene.hpp"

#include <X11/Xlib.h>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <vtkImageData.h>
#include <vtkNew.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkWindowToImageFilter.h>

namespace ns::ui {
namespace {

bool finite3(const std::array<double, 3>& v)
{
    return std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]);
}

} // namespace

QString offscreenGlUnavailableReason()
{
    const char* display = std::getenv("DISPLAY");
    if (!display || !*display) {
        return QStringLiteral("no X display (DISPLAY is not set); VTK renders through GLX on this system, "
                              "run under Xvfb (xvfb-run) for the 3D view");
    }
    Display* dpy = XOpenDisplay(nullptr);
    if (!dpy) return QStringLiteral("the X display %1 cannot be opened").arg(QString::fromLocal8Bit(display));
    int opcode = 0, event = 0, error = 0;
    const bool glx = XQueryExtension(dpy, "GLX", &opcode, &event, &error) != 0;
    XCloseDisplay(dpy);
    if (!glx) return QStringLiteral("the X display %1 has no GLX extension").arg(QString::fromLocal8Bit(display));
    return {};
}

namespace {

struct SceneGeometry {
    SlaveGeometry slave{};
    sim::PhantomParams phantom = sim::PhantomParams::defaults();
};

// The geometry the session was recorded with; its defaults where a section is missing; an Error
// naming the field when the stored configuration cannot be read.
Result<SceneGeometry> sessionGeometry(const SessionReader& reader)
{
    if (reader.configJson().empty()) return SceneGeometry{};
    const Result<Json> json = parseJsonText(reader.configJson(), reader.path() + " (configuration)");
    if (!json) return json.error();
    return configResult([&] { // the section readers' errors end here
        SceneGeometry g;
        const JsonReader root(*json, "");
        if (json->contains("slave")) g.slave = SlaveGeometry::fromJson(root.object("slave"));
        if (json->contains("phantom")) g.phantom = sim::PhantomParams::fromJson(root.object("phantom"));
        return g;
    });
}

// Renders the scene's renderers offscreen into an image; empty image + reason on failure.
QImage renderOffscreen(SlaveScene& scene, int width, int height, QString& unavailable)
{
    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    window->SetMultiSamples(0);
    window->SetSize(width, height);
    window->AddRenderer(scene.renderer());
    window->AddRenderer(scene.closeUpRenderer());
    if (!window->SupportsOpenGL()) {
        unavailable = QStringLiteral("no usable OpenGL context for VTK on display %1")
                          .arg(QString::fromLocal8Bit(std::getenv("DISPLAY")));
        return {};
    }
    window->Render();
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(window);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkImageData* img = grab->GetOutput();
    int dims[3] = {0, 0, 0};
    img->GetDimensions(dims);
    if (dims[0] <= 0 || dims[1] <= 0 || img->GetNumberOfScalarComponents() != 3) {
        unavailable = QStringLiteral("VTK returned no image");
        return {};
    }
    QImage out(dims[0], dims[1], QImage::Format_RGB888);
    const auto* src = static_cast<const unsigned char*>(img->GetScalarPointer());
    for (int y = 0; y < dims[1]; ++y) // VTK's rows go bottom-up
        std::memcpy(out.scanLine(dims[1] - 1 - y), src + static_cast<std::size_t>(y) * dims[0] * 3,
                    static_cast<std::size_t>(dims[0]) * 3);
    window->Finalize();
    return out;
}

QString passCaption(const InsertionPass& pass, std::size_t trajectoryPoints)
{
    const ControlSample& c = pass.deepest.sample;
    QString caption = QStringLiteral("Pass %1: the slave at the deepest point, t = %2 s: needle depth %3 mm")
                          .arg(pass.number)
                          .arg(c.time, 0, 'f', 2)
                          .arg(c.needleDepth * 1e3, 0, 'f', 1);
    if (pass.plan.valid) caption += QStringLiteral(", tip to target %1 mm").arg(pass.deepest.toTarget * 1e3, 0, 'f', 2);
    caption += QStringLiteral("; orange: the tip trajectory of the pass up to then (%1 points)").arg(trajectoryPoints);
    if (pass.plan.valid) caption += QStringLiteral(", green: the planned line");
    caption += QStringLiteral(". Inset: close-up of the phantom along the plan.");
    return caption;
}

} // namespace

Result<SnapshotResult> renderPassSnapshot(const SessionReader& reader, const InsertionPass& pass, int width, int height)
{
    SnapshotResult r;
    if (reader.info().sampleCount == 0 || pass.samples == 0) {
        r.unavailable = QStringLiteral("the session has no samples in this pass");
        return r;
    }
    const Result<SceneGeometry> stored = sessionGeometry(reader);
    if (!stored) {
        r.unavailable = QStringLiteral("the session's configuration cannot be read: ") +
                        QString::fromStdString(stored.error().message());
        return r;
    }
    const SceneGeometry& geo = *stored;
    const ControlSample& at = pass.deepest.sample;
    if (!pass.inserted) {
        r.unavailable = QStringLiteral("the needle did not enter the tissue in this pass");
        return r;
    }
    if (!finite3(at.slaveMu) || !std::isfinite(at.slavePlateDistance) || !std::isfinite(at.needleDepth)) {
        r.unavailable = QStringLiteral("the deepest sample has no slave pose (the slave bus was not recorded)");
        return r;
    }
    if (const QString why = offscreenGlUnavailableReason(); !why.isEmpty()) {
        r.unavailable = why;
        return r;
    }
    const PhantomGeometry pg = PhantomGeometry::fromParams(geo.phantom);
    SlaveScene scene(geo.slave, pg);
    SlaveViewState st;
    st.mu = Vec3(at.slaveMu[0], at.slaveMu[1], at.slaveMu[2]);
    st.plateDistance = at.slavePlateDistance;
    st.legLength = at.legLength;
    st.needleDepth = at.needleDepth;
    st.targetSet = pass.plan.valid;
    st.target = pass.plan.valid ? Vec3(pass.plan.target[0], pass.plan.target[1], pass.plan.target[2]) : pg.targetCentre;
    const Result<std::vector<ControlSample>> samples = reader.samples(pass.start, at.time);
    if (!samples) return samples.error();
    for (const ControlSample& s : *samples)
        if (finite3(s.tipPosition)) scene.appendTrajectory(Vec3(s.tipPosition[0], s.tipPosition[1], s.tipPosition[2]));
    scene.update(st);
    r.image = renderOffscreen(scene, width, height, r.unavailable);
    if (!r.image.isNull()) r.caption = passCaption(pass, scene.trajectorySize());
    return r;
}

Result<std::vector<SnapshotResult>> renderPassSnapshots(const SessionReader& reader, int width, int height)
{
    const Result<SessionSummary> sum = summarizeSession(reader);
    if (!sum) return sum.error();
    std::vector<SnapshotResult> out;
    for (const InsertionPass& p : sum->passes) {
        Result<SnapshotResult> shot = renderPassSnapshot(reader, p, width, height);
        if (!shot) return shot.error();
        out.push_back(std::move(*shot));
    }
    return out;
}

} // namespace ns::ui
