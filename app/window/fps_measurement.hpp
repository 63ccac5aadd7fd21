#pragma once
// `needlesteer-console --measure-fps SECONDS`: every pass of the event loop advances the demo (if
// any), asks both views, the plot (and the image views, when shown) to repaint (Qt composes the window once per pass)
// and, after SECONDS, prints the frame rates, the paint time per frame, the process CPU per window frame and, on the
// real loop, the loop's timing while the GUI drew flat out; then quits.
#include "core/rt/control_loop.hpp"

#include <QElapsedTimer>
#include <QObject>
#include <QTimer>
#include <cstdint>
#include <functional>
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
    /// `advanceDemo`: called every pass (empty on the real loop: the controller's timer feeds the
    /// window); `controller`: the running loop's controller, or null.
    FpsMeasurement(ui::MainWindow& window, double seconds, std::function<void()> advanceDemo,
                   std::function<ConsoleController*()> controller);
    void start() { driver_.start(); }
    /// Also renders these views every pass (the image views, when shown) and reports their rate.
    void setImageViews(std::vector<ui::VtkView*> views) { imageViews_ = std::move(views); }

private:
    void pass();
    void begin();
    void report(double elapsed);
    void reportImageViews(double elapsed);
    void reportLoop(ConsoleController& controller);

    ui::MainWindow& window_;
    double duration_;
    std::function<void()> advanceDemo_;
    std::function<ConsoleController*()> controller_;
    QTimer driver_;
    bool started_ = false;
    QElapsedTimer clock_;
    std::uint64_t slave_ = 0, master_ = 0, plot_ = 0, updates_ = 0;
    double slaveSeconds_ = 0, masterSeconds_ = 0, plotSeconds_ = 0;
    double cpu_ = 0;
    std::vector<ui::VtkView*> imageViews_;
    std::uint64_t imageFrames_ = 0;
    double imageSeconds_ = 0;
    LoopStatsSummary loopBefore_{};
};

} // namespace ns::app
