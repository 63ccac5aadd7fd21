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

SnapshotResult renderFinalPoseSnapshot(const SessionReader& reader, int width, int height)
{
    SnapshotResult r;
    if (reader.info().sampleCount == 0) {
        r.unavailable = QStringLiteral("the session has no samples");
        return r;
    }
    // The geometry the session was recorded with; its defaults where a section is missing.
    SlaveGeometry slave{};
    sim::PhantomParams phantom = sim::PhantomParams::defaults();
    if (!reader.configJson().empty()) {
        const Json json = parseJsonText(reader.configJson(), reader.path() + " (configuration)");
        const JsonReader root(json, "");
        if (json.contains("slave")) slave = SlaveGeometry::fromJson(root.object("slave"));
        if (json.contains("phantom")) phantom = sim::PhantomParams::fromJson(root.object("phantom"));
    }
    const SessionSummary sum = summarizeSession(reader);
    const ControlSample& last = sum.finalSample;
    if (!finite3(last.slaveMu) || !std::isfinite(last.slavePlateDistance) || !std::isfinite(last.needleDepth)) {
        r.unavailable = QStringLiteral("the final sample has no slave pose (the slave bus was not recorded)");
        return r;
    }
    if (const QString why = offscreenGlUnavailableReason(); !why.isEmpty()) {
        r.unavailable = why;
        return r;
    }

    const SessionPlan& plan = reader.info().plan;
    const PhantomGeometry pg = PhantomGeometry::fromParams(phantom);
    SlaveScene scene(slave, pg);
    SlaveViewState st;
    st.mu = Vec3(last.slaveMu[0], last.slaveMu[1], last.slaveMu[2]);
    st.plateDistance = last.slavePlateDistance;
    st.legLength = last.legLength;
    st.needleDepth = last.needleDepth;
    st.targetSet = plan.valid;
    st.target = plan.valid ? Vec3(plan.target[0], plan.target[1], plan.target[2]) : pg.targetCentre;
    reader.forEachBlock([&](std::span<const ControlSample> block) {
        for (const ControlSample& s : block)
            if (finite3(s.tipPosition))
                scene.appendTrajectory(Vec3(s.tipPosition[0], s.tipPosition[1], s.tipPosition[2]));
    });
    scene.update(st);

    vtkNew<vtkRenderWindow> window;
    window->SetOffScreenRendering(1);
    window->SetMultiSamples(0);
    window->SetSize(width, height);
    window->AddRenderer(scene.renderer());
    window->AddRenderer(scene.closeUpRenderer());
    if (!window->SupportsOpenGL()) {
        r.unavailable = QStringLiteral("no usable OpenGL context for VTK on display %1")
                            .arg(QString::fromLocal8Bit(std::getenv("DISPLAY")));
        return r;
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
        r.unavailable = QStringLiteral("VTK returned no image");
        return r;
    }
    QImage out(dims[0], dims[1], QImage::Format_RGB888);
    const auto* src = static_cast<const unsigned char*>(img->GetScalarPointer());
    for (int y = 0; y < dims[1]; ++y) // VTK's rows go bottom-up
        std::memcpy(out.scanLine(dims[1] - 1 - y), src + static_cast<std::size_t>(y) * dims[0] * 3,
                    static_cast<std::size_t>(dims[0]) * 3);
    r.image = out;
    window->Finalize();

    QString caption = QStringLiteral("The slave at the final pose, t = %1 s: needle depth %2 mm")
                          .arg(last.time, 0, 'f', 2)
                          .arg(last.needleDepth * 1e3, 0, 'f', 1);
    if (sum.finalTipToTarget)
        caption += QStringLiteral(", tip to target %1 mm").arg(*sum.finalTipToTarget * 1e3, 0, 'f', 1);
    caption += QStringLiteral("; orange: the tip trajectory (%1 points)").arg(scene.trajectorySize());
    if (plan.valid) caption += QStringLiteral(", green: the planned line");
    caption += QStringLiteral(". Inset: close-up of the phantom along the plan.");
    r.caption = caption;
    return r;
}

} // namespace ns::ui
