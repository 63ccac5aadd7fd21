#pragma once
// `needlesteer-console --measure-fps SECONDS` (app/README.md): one run, three phases of SECONDS each,
// then a report and quit:
//   1. idle: left alone in Ready (the rig booted, nothing moving, the window polling as usual):
//      process CPU % of a core, frames drawn, the loop's period error with the GUI idle;
//   2. input latency (the real loop on the simulated rig): arrow keys (tilt, alternately right and
//      left) posted as key events into Qt's event queue (to the master view, as if it had the
//      focus); from each event's time stamp to the end of the master view's first render that shows
//      the master moved by 0.1 deg (a fifth of the key's step), p50/p99;
//   3. moving: the scripted operator (`--script`) started, or the demo advanced, and every pass of
//      the event loop asks both views, the plot (and the image views, when shown) to render (flat
//      out): frame rates, paint time per frame, process CPU per window frame, the loop's period
//      error with the GUI busy.
// The loop's figures of a phase are its own statistics window, restarted at the phase's start
// (core/rt: LoopStats::restartWindow), so idle and busy are compared in the same run.
// Then the resident memory (VmRSS, VmHWM). The figures' arithmetic: app/console/console_measurement.
#include "app/console/console_measurement.hpp"
#include "core/rt/control_loop.hpp"
#include "ui/view_state.hpp"

#include <QElapsedTimer>
#include <QObject>
#include <QTimer>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

namespace ns::ui {
class MainWindow;
class VtkView;
} // namespace ns::ui

namespace ns::app {

class ConsoleController;

class FpsMeasurement : public QObject {
    Q_OBJECT
public:
    /// `advanceDemo`: called every moving pass (empty on the real loop: the controller's timer feeds
    /// the window); `controller`: the running loop's controller, or null; `startMoving`: starts the
    /// scripted operator at the moving phase (empty: nothing to start).
    FpsMeasurement(ui::MainWindow& window, double seconds, std::function<void()> advanceDemo,
                   std::function<ConsoleController*()> controller, std::function<void()> startMoving = {});
    void start();
    /// Also renders these views every moving pass (the image views, when shown) and reports their rate.
    void setImageViews(std::vector<ui::VtkView*> views) { imageViews_ = std::move(views); }
    /// Also prints the figures as one JSON line ("measure-fps-json: {...}").
    void setJson(bool on) { json_ = on; }

private:
    enum class Phase { Warmup, Idle, Latency, Moving, Done };
    void warmupTick();
    void beginIdle();
    void endIdle();
    void beginLatency();
    void postKey();
    void onMasterFrame();
    void beginMoving();
    void pass();
    void finish();
    void reportImageViews(double elapsed);
    double cpuNow() const;
    /// The loop's statistics over the running phase (its own window); nullopt if not yet published.
    std::optional<LoopWindow> phaseLoopWindow(ConsoleController& c) const;

    ui::MainWindow& window_;
    double duration_;
    std::function<void()> advanceDemo_;
    std::function<ConsoleController*()> controller_;
    std::function<void()> startMoving_;
    Phase phase_ = Phase::Warmup;
    QTimer driver_; ///< moving: 0 ms, a pass per event-loop turn
    QTimer tick_;   ///< warm-up checks
    QElapsedTimer clock_;
    QElapsedTimer sinceStart_;
    double phaseStart_ = 0, cpuStart_ = 0;
    std::uint64_t slave_ = 0, slaveInset_ = 0, master_ = 0, plot_ = 0, updates_ = 0;
    double slaveSeconds_ = 0, masterSeconds_ = 0, plotSeconds_ = 0;
    MeasurementFigures figures_;
    LatencyProbe probe_;
    ui::MasterViewState baseline_;
    int presses_ = 0;
    std::uint64_t pressSerial_ = 0;
    std::uint64_t loopEpoch_ = 0; ///< the loop statistics' window restarted at the phase's start
    std::vector<ui::VtkView*> imageViews_;
    std::uint64_t imageFrames_ = 0;
    double imageSeconds_ = 0;
    bool json_ = false;
};

} // namespace ns::app
