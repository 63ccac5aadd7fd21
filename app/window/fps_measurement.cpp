#include "app/window/fps_measurement.hpp"

#include "app/console/console_controller.hpp"
#include "ui/force_plot.hpp"
#include "ui/main_window.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <cstdio>
#include <sys/resource.h>

namespace ns::app {

namespace {

/// Process CPU time (all threads, Mesa's rasteriser threads included), s: on a shared machine a
/// steadier measure of the cost than the wall clock.
double cpuSeconds()
{
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec) * 1e-6;
}

double framesSince(std::uint64_t now, std::uint64_t before)
{
    return static_cast<double>(now - before);
}

double msPerFrame(double total, double frames)
{
    return frames > 0 ? total / frames * 1e3 : 0.0;
}

} // namespace

FpsMeasurement::FpsMeasurement(ui::MainWindow& window, double seconds, std::function<void()> advanceDemo,
                               std::function<ConsoleController*()> controller)
    : QObject(&window), window_(window), duration_(seconds), advanceDemo_(std::move(advanceDemo)),
      controller_(std::move(controller))
{
    driver_.setInterval(0);
    connect(&driver_, &QTimer::timeout, this, &FpsMeasurement::pass);
}

void FpsMeasurement::begin()
{
    started_ = true;
    clock_.start();
    slave_ = window_.slaveView()->frameCount();
    master_ = window_.masterView()->frameCount();
    plot_ = window_.forcePlot()->paintCount();
    slaveSeconds_ = window_.slaveView()->paintSeconds();
    masterSeconds_ = window_.masterView()->paintSeconds();
    plotSeconds_ = window_.forcePlot()->paintSeconds();
    cpu_ = cpuSeconds();
    imageFrames_ = 0;
    imageSeconds_ = 0;
    for (const ui::VtkView* v : imageViews_) {
        imageFrames_ += v->frameCount();
        imageSeconds_ += v->paintSeconds();
    }
    if (ConsoleController* c = controller_()) loopBefore_ = c->snapshot().loop;
}

void FpsMeasurement::pass()
{
    ui::VtkView* slaveView = window_.slaveView();
    ui::VtkView* masterView = window_.masterView();
    if (!started_) {
        // Start counting once both views have rendered a first frame (context, shaders).
        if (slaveView->frameCount() < 2 || masterView->frameCount() < 2) {
            if (advanceDemo_) advanceDemo_();
            return;
        }
        begin();
    }
    if (advanceDemo_) advanceDemo_(); // else the controller's timer feeds the real loop's state
    slaveView->update();              // both views and the plot render every pass, moving or not
    masterView->update();
    window_.forcePlot()->update();
    for (ui::VtkView* v : imageViews_)
        v->update();
    ++updates_;
    const double elapsed = clock_.nsecsElapsed() * 1e-9;
    if (elapsed < duration_) return;
    driver_.stop();
    report(elapsed);
    if (!imageViews_.empty()) reportImageViews(elapsed);
    if (ConsoleController* c = controller_()) reportLoop(*c);
    std::fflush(stdout);
    QApplication::quit();
}

void FpsMeasurement::report(double elapsed)
{
    ui::VtkView* slaveView = window_.slaveView();
    ui::VtkView* masterView = window_.masterView();
    ui::ForcePlot* plot = window_.forcePlot();
    const double slaveFrames = framesSince(slaveView->frameCount(), slave_);
    const double masterFrames = framesSince(masterView->frameCount(), master_);
    const double plotFrames = framesSince(plot->paintCount(), plot_);
    std::printf("measure-fps: %.1f s at %dx%d (%s): slave view %.1f fps, master view %.1f fps, "
                "force plot %.1f fps; per frame: slave %.1f ms, master %.1f ms, plot %.1f ms in paint; "
                "%.0f ms CPU per window frame (all threads); %llu state updates\n",
                elapsed, window_.width(), window_.height(),
                advanceDemo_ ? "demo running" : "real loop on the simulated rig", slaveFrames / elapsed,
                masterFrames / elapsed, plotFrames / elapsed,
                msPerFrame(slaveView->paintSeconds() - slaveSeconds_, slaveFrames),
                msPerFrame(masterView->paintSeconds() - masterSeconds_, masterFrames),
                msPerFrame(plot->paintSeconds() - plotSeconds_, plotFrames),
                msPerFrame(cpuSeconds() - cpu_, slaveFrames), static_cast<unsigned long long>(updates_));
}

void FpsMeasurement::reportImageViews(double elapsed)
{
    std::uint64_t frames = 0;
    double seconds = 0;
    for (const ui::VtkView* v : imageViews_) {
        frames += v->frameCount();
        seconds += v->paintSeconds();
    }
    const double shown = framesSince(frames, imageFrames_);
    const double perView = shown / static_cast<double>(imageViews_.size());
    std::printf("measure-fps: %zu image views %.1f fps each (%.0f frames in all), %.1f ms per image-view frame "
                "in paint\n",
                imageViews_.size(), perView / elapsed, shown, msPerFrame(seconds - imageSeconds_, shown));
}

void FpsMeasurement::reportLoop(ConsoleController& controller)
{
    // The loop's timing while the GUI drew flat out (summaries since the loop started; the
    // misses are counted over the measurement only).
    controller.poll();
    const LoopStatsSummary& l = controller.snapshot().loop;
    std::printf("measure-fps: loop %llu cycles, %llu deadline misses during the measurement; period "
                "error p50 %.1f us, p99 %.1f us, p99.9 %.1f us, max %.1f us; compute p99 %.1f us\n",
                static_cast<unsigned long long>(l.cycles),
                static_cast<unsigned long long>(l.deadlineMisses - loopBefore_.deadlineMisses), l.periodError.p50 * 1e6,
                l.periodError.p99 * 1e6, l.periodError.p999 * 1e6, l.periodError.max * 1e6, l.computeTime.p99 * 1e6);
}

} // namespace ns::app
