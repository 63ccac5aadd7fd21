#include "app/window/fps_measurement.hpp"

#include "app/console/console_controller.hpp"
#include "core/text/number_text.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QKeyEvent>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/resource.h>

namespace ns::app {

namespace {

constexpr double kShownTiltRad = 0.1 * 3.14159265358979323846 / 180.0; ///< a key's effect is shown past this
constexpr int kKeyTimeoutMs = 1000;                                    ///< a press not shown by then is missed
constexpr int kSettleMs = 400;                                         ///< between presses: the master settles
constexpr double kWarmupTimeoutS = 30;

/// Process CPU time (all threads, Mesa's rasteriser threads included), s: on a shared machine a
/// steadier measure of the cost than the wall clock.
double processCpuSeconds()
{
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

double perFrame(double total, std::uint64_t frames)
{
    return frames > 0 ? total / static_cast<double>(frames) : 0.0;
}

std::string procSelfStatus()
{
    std::ifstream in("/proc/self/status");
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
}

} // namespace

FpsMeasurement::FpsMeasurement(ui::MainWindow& window, double seconds, std::function<void()> advanceDemo,
                               std::function<ConsoleController*()> controller, std::function<void()> startMoving)
    : QObject(&window), window_(window), duration_(seconds), advanceDemo_(std::move(advanceDemo)),
      controller_(std::move(controller)), startMoving_(std::move(startMoving)),
      probe_([this] { return clock_.nsecsElapsed() * 1e-9; })
{
    driver_.setInterval(0);
    connect(&driver_, &QTimer::timeout, this, &FpsMeasurement::pass);
    tick_.setInterval(100);
    connect(&tick_, &QTimer::timeout, this, &FpsMeasurement::warmupTick);
    connect(window_.masterView(), &ui::VtkView::frameRendered, this, &FpsMeasurement::onMasterFrame);
}

void FpsMeasurement::start()
{
    clock_.start();
    sinceStart_.start();
    tick_.start();
}

double FpsMeasurement::cpuNow() const
{
    return processCpuSeconds();
}

void FpsMeasurement::warmupTick()
{
    // Both views have rendered (context, shaders) and the rig is up in Ready (the demo: at once).
    const bool drawn = window_.slaveView()->frameCount() >= 2 && window_.masterView()->frameCount() >= 2;
    ConsoleController* c = controller_();
    const bool ready = !c || c->viewState().status.state == ui::SupervisorState::Ready;
    const double t = sinceStart_.nsecsElapsed() * 1e-9;
    if ((drawn && ready && t > 2.0) || t > kWarmupTimeoutS) {
        tick_.stop();
        beginIdle();
    }
}

void FpsMeasurement::beginIdle()
{
    phase_ = Phase::Idle;
    phaseStart_ = probe_.now();
    cpuStart_ = cpuNow();
    slave_ = window_.slaveView()->frameCount();
    master_ = window_.masterView()->frameCount();
    plot_ = window_.forcePlot()->paintCount();
    if (ConsoleController* c = controller_()) loopEpoch_ = c->restartLoopStatsWindow();
    QTimer::singleShot(static_cast<int>(duration_ * 1e3), this, &FpsMeasurement::endIdle);
}

void FpsMeasurement::endIdle()
{
    figures_.idleSeconds = probe_.now() - phaseStart_;
    figures_.idleCpuPercent = cpuPercentOfCore(cpuNow() - cpuStart_, figures_.idleSeconds);
    figures_.idleSlaveFrames = window_.slaveView()->frameCount() - slave_;
    figures_.idleMasterFrames = window_.masterView()->frameCount() - master_;
    figures_.idlePlotPaints = window_.forcePlot()->paintCount() - plot_;
    if (ConsoleController* c = controller_()) figures_.loopIdle = phaseLoopWindow(*c);
    if (controller_() && !advanceDemo_)
        beginLatency();
    else
        beginMoving();
}

void FpsMeasurement::beginLatency()
{
    phase_ = Phase::Latency;
    phaseStart_ = probe_.now();
    postKey();
}

void FpsMeasurement::postKey()
{
    if (phase_ != Phase::Latency) return;
    if (probe_.waiting()) probe_.giveUp();
    if (probe_.now() - phaseStart_ >= duration_) {
        beginMoving();
        return;
    }
    baseline_ = window_.shownMasterState();
    // Alternately right and left (tilt about y): the master comes back where it was.
    const Qt::Key key = (presses_++ % 2 == 0) ? Qt::Key_Right : Qt::Key_Left;
    QWidget* target = window_.masterView();
    const double stamp = probe_.posted();
    auto* press = new QKeyEvent(QEvent::KeyPress, key, Qt::NoModifier);
    press->setTimestamp(static_cast<quint64>(stamp * 1e3));
    QCoreApplication::postEvent(target, press);
    QCoreApplication::postEvent(target, new QKeyEvent(QEvent::KeyRelease, key, Qt::NoModifier));
    const std::uint64_t serial = ++pressSerial_;
    QTimer::singleShot(kKeyTimeoutMs, this, [this, serial] {
        if (serial == pressSerial_ && probe_.waiting()) postKey(); // not shown in time: missed, next press
    });
}

void FpsMeasurement::onMasterFrame()
{
    if (phase_ != Phase::Latency || !probe_.waiting()) return;
    const Vec3 moved = window_.shownMasterState().mu - baseline_.mu;
    probe_.frame(moved.cwiseAbs().maxCoeff() > kShownTiltRad);
    if (!probe_.waiting()) {
        ++pressSerial_; // the timeout of this press is void
        QTimer::singleShot(kSettleMs, this, &FpsMeasurement::postKey);
    }
}

void FpsMeasurement::beginMoving()
{
    phase_ = Phase::Moving;
    figures_.latency = summarizeSamples(probe_.latencies());
    figures_.latencyMissed = probe_.missed();
    if (startMoving_) startMoving_();
    phaseStart_ = probe_.now();
    cpuStart_ = cpuNow();
    slave_ = window_.slaveView()->frameCount();
    slaveInset_ = window_.slaveView()->insetFrameCount();
    master_ = window_.masterView()->frameCount();
    plot_ = window_.forcePlot()->paintCount();
    slaveSeconds_ = window_.slaveView()->paintSeconds();
    masterSeconds_ = window_.masterView()->paintSeconds();
    plotSeconds_ = window_.forcePlot()->paintSeconds();
    imageFrames_ = 0;
    imageSeconds_ = 0;
    for (const ui::VtkView* v : imageViews_) {
        imageFrames_ += v->frameCount();
        imageSeconds_ += v->paintSeconds();
    }
    if (ConsoleController* c = controller_()) loopEpoch_ = c->restartLoopStatsWindow();
    driver_.start();
}

void FpsMeasurement::pass()
{
    if (advanceDemo_) advanceDemo_(); // else the controller's timer feeds the real loop's state
    // Both views and the plot render every pass, moving or not (flat out).
    window_.slaveView()->requestRender();
    window_.masterView()->requestRender();
    window_.forcePlot()->update();
    for (ui::VtkView* v : imageViews_)
        v->requestRender();
    ++updates_;
    if (probe_.now() - phaseStart_ < duration_) return;
    driver_.stop();
    finish();
}

void FpsMeasurement::finish()
{
    phase_ = Phase::Done;
    const double elapsed = probe_.now() - phaseStart_;
    const ui::VtkView* slaveView = window_.slaveView();
    const ui::VtkView* masterView = window_.masterView();
    const ui::ForcePlot* plot = window_.forcePlot();
    MeasurementFigures& f = figures_;
    f.width = window_.width();
    f.height = window_.height();
    f.mode = advanceDemo_ ? "demo running" : "real loop on the simulated rig";
    f.movingSeconds = elapsed;
    const std::uint64_t slaveFrames = slaveView->frameCount() - slave_;
    const std::uint64_t masterFrames = masterView->frameCount() - master_;
    const std::uint64_t plotFrames = plot->paintCount() - plot_;
    f.slaveFps = static_cast<double>(slaveFrames) / elapsed;
    f.slaveFrames = slaveFrames;
    f.slaveInsetFrames = slaveView->insetFrameCount() - slaveInset_;
    f.masterFps = static_cast<double>(masterFrames) / elapsed;
    f.plotFps = static_cast<double>(plotFrames) / elapsed;
    f.slavePaint = perFrame(slaveView->paintSeconds() - slaveSeconds_, slaveFrames);
    f.masterPaint = perFrame(masterView->paintSeconds() - masterSeconds_, masterFrames);
    f.plotPaint = perFrame(plot->paintSeconds() - plotSeconds_, plotFrames);
    f.cpuPerFrame = perFrame(cpuNow() - cpuStart_, slaveFrames);
    f.stateUpdates = updates_;
    if (ConsoleController* c = controller_()) {
        c->poll();
        f.loopBusy = phaseLoopWindow(*c);
    }
    const std::string status = procSelfStatus();
    f.rssBytes = procStatusBytes(status, "VmRSS");
    f.peakRssBytes = procStatusBytes(status, "VmHWM");
    std::fputs(measurementText(f).c_str(), stdout);
    if (!imageViews_.empty()) reportImageViews(elapsed);
    if (json_) std::printf("measure-fps-json: %s\n", measurementJson(f).c_str());
    std::fflush(stdout);
    QApplication::quit();
}

std::optional<LoopWindow> FpsMeasurement::phaseLoopWindow(ConsoleController& c) const
{
    // The loop publishes its statistics every 100 cycles: the window seen ends up to 0.1 s (and a
    // display poll) before the phase; a window of another epoch is not this phase's.
    const LoopWindowSummary& window = c.snapshot().loop.window;
    if (window.epoch != loopEpoch_) return std::nullopt;
    return loopWindowOf(window);
}

void FpsMeasurement::reportImageViews(double elapsed)
{
    std::uint64_t frames = 0;
    double seconds = 0;
    for (const ui::VtkView* v : imageViews_) {
        frames += v->frameCount();
        seconds += v->paintSeconds();
    }
    const std::uint64_t shown = frames - imageFrames_;
    const double perView = static_cast<double>(shown) / static_cast<double>(imageViews_.size());
    std::printf("measure-fps: %zu image views %s fps each (%llu frames in all), %s ms per image-view frame in paint\n",
                imageViews_.size(), formatFixed(perView / elapsed, 1).c_str(), static_cast<unsigned long long>(shown),
                formatFixed(perFrame(seconds - imageSeconds_, shown) * 1e3, 1).c_str());
}

} // namespace ns::app
