#include "ui/console_runtime.hpp"

#include "hardware/sim/sim_stack.hpp"
#include "ui/console_controller.hpp"
#include "ui/main_window.hpp"
#include "ui/virtual_master_dock.hpp"

#include <cstdio>

namespace ns::ui {

ConsoleRuntime::ConsoleRuntime(MainWindow& window, ConsoleRuntimeOptions options, QObject* parent)
    : QObject(parent), window_(window), options_(std::move(options))
{
}

ConsoleRuntime::~ConsoleRuntime()
{
    stop();
}

ControlLoop* ConsoleRuntime::loop() const
{
    return sim_ ? &sim_->loop() : nullptr;
}

bool ConsoleRuntime::start(const Json& config)
{
    stop();
    error_.clear();
    if (!startSimulated(config)) return false;
    config_ = config;
    emit started();
    return true;
}

bool ConsoleRuntime::startSimulated(const Json& config)
{
    std::unique_ptr<sim::SimStack> stack;
    try {
        sim::SimStackOptions so;
        so.timeMode = options_.timeMode;
        so.realTimeScheduling = options_.realTimeScheduling;
        so.tracePath = options_.tracePath;
        stack = std::make_unique<sim::SimStack>(config, so);
    } catch (const std::exception& e) {
        error_ = e.what();
        return false;
    }
    if (!stack->boot()) {
        error_ = "boot failed: " + stack->error();
        return false;
    }
    const double handle0 = stack->simRig().groundTruth().handlePosition; // before the loop runs
    startRecording(stack->loop(), config);
    const RtSetupStatus rt = stack->start();
    if (rt.warning[0] != '\0') std::fprintf(stderr, "needlesteer-console: %s\n", rt.warning.data());
    sim_ = std::move(stack);
    controller_ = std::make_unique<ConsoleController>(sim_->loop());
    controller_->setBackendName("simulated rig (real-time loop, 1 kHz)");
    controller_->setRecording(recording_.get());
    controller_->attach(&window_);

    if (!hand_) {
        const JsonReader root(config, "");
        const double stroke = MasterGeometry::fromJson(root.object("master")).handleStroke;
        hand_ = new VirtualMasterDock(stroke > 0 ? stroke : 0.130, &window_, &window_);
        window_.addDockWidget(Qt::LeftDockWidgetArea, hand_);
    }
    hand_->setPose(Vec3::Zero(), handle0);
    sim::VirtualOperator* op = &sim_->simRig().virtualOperator(); // locked: any thread
    QObject::disconnect(handConnection_);
    handConnection_ = connect(hand_, &VirtualMasterDock::poseRequested, this,
                              [op](const Vec3& mu, double h) { op->setTargetPose(mu, h); });
    controller_->poll();
    controller_->start();
    return true;
}

void ConsoleRuntime::stop()
{
    if (!controller_ && !sim_) return;
    emit stopping();
    if (controller_) controller_->stop();
    QObject::disconnect(handConnection_);
    if (sim_) sim_->stop();
    if (recording_) recording_->finish(); // the loop has stopped: drains the rest, writes the result
    controller_.reset();
    recording_.reset();
    sim_.reset();
}

void ConsoleRuntime::startRecording(ControlLoop& loop, const Json& config)
{
    recording_.reset();
    if (!options_.record) return;
    recording_ = std::make_unique<SessionRecording>(loop, config, options_.session);
    if (!recording_->start())
        std::fprintf(stderr, "needlesteer-console: not recording: %s\n", recording_->error().c_str());
}

void ConsoleRuntime::setOperatorNotes(const std::string& notes)
{
    options_.session.operatorNotes = notes;
    if (recording_) recording_->setOperatorNotes(notes);
}

bool ConsoleRuntime::restart(const Json& config)
{
    if (controller_ && isEngaged(controller_->snapshot().state)) {
        error_ = std::string("the robot is engaged (") + toString(controller_->snapshot().state) +
                 "): disengage before the rig restarts with a new configuration";
        return false;
    }
    const Json previous = config_;
    if (start(config)) return true;
    // The new configuration did not come up: go back to the one that ran, keeping the reason.
    const std::string reason = error_;
    if (!previous.is_null() && start(previous))
        error_ = reason + " (the previous configuration is running again)";
    else
        error_ = reason;
    return false;
}

} // namespace ns::ui
