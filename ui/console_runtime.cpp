#include "ui/console_runtime.hpp"

#include "hardware/can/loopback_transport.hpp"
#include "hardware/can/socketcan_transport.hpp"
#include "hardware/rig/rig_stack.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "ui/console_controller.hpp"
#include "ui/diagnostics_panel.hpp"
#include "ui/main_window.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QDockWidget>
#include <cstdio>
#include <filesystem>

namespace ns::ui {

/// The hardware backend: the buses' transports and the console's stack over them.
struct ConsoleRuntime::Hardware {
    can::MonotonicClock clock;
    std::vector<std::unique_ptr<can::CanTransport>> transports;
    std::unique_ptr<rig::RigStack> stack;
};

std::vector<std::string> splitInterfaces(const std::string& text)
{
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t comma = std::min(text.find(',', start), text.size());
        if (comma > start) out.push_back(text.substr(start, comma - start));
        start = comma + 1;
    }
    return out;
}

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
    rig::RigStack* s = rigStack();
    return s ? &s->loop() : nullptr;
}

rig::RigStack* ConsoleRuntime::rigStack() const
{
    if (sim_) return &sim_->consoleStack();
    if (hw_) return hw_->stack.get();
    return nullptr;
}

bool ConsoleRuntime::start(const Json& config)
{
    stop();
    error_.clear();
    if (!(options_.canInterfaces.empty() ? startSimulated(config) : startHardware(config))) return false;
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
    controller_->setLimits(sim_->cycle().config());
    controller_->setBackendName("simulated rig (real-time loop, 1 kHz)");
    controller_->setGuidanceParams(guidanceParamsFrom(sim_->cycle().config()));
    controller_->setRecording(recording_.get());
    controller_->attach(&window_);

    if (!hand_) {
        const JsonReader root(config, "");
        const double stroke = MasterGeometry::fromJson(root.object("master")).handleStroke;
        hand_ = new VirtualMasterDock(stroke > 0 ? stroke : 0.130, &window_, &window_);
        window_.addSimulatorDock(hand_, Qt::LeftDockWidgetArea); // put back by View > Reset layout
    }
    hand_->setPose(Vec3::Zero(), handle0);
    sim::VirtualOperator* op = &sim_->simRig().virtualOperator(); // locked: any thread
    QObject::disconnect(handConnection_);
    handConnection_ = connect(hand_, &VirtualMasterDock::poseRequested, this,
                              [op](const Vec3& mu, double h) { op->setTargetPose(mu, h); });
    connectDiagnostics();
    controller_->poll();
    controller_->start();
    return true;
}

bool ConsoleRuntime::startHardware(const Json& config)
{
    auto hw = std::make_unique<Hardware>();
    rig::RigLayout layout;
    try {
        layout = rig::RigLayout::fromJson(config);
    } catch (const std::exception& e) {
        error_ = e.what();
        return false;
    }
    const bool loopback = options_.canInterfaces.size() == 1 && options_.canInterfaces.front() == "loopback";
    if (!loopback && options_.canInterfaces.size() != layout.buses.size()) {
        std::string names;
        for (const auto& b : layout.buses)
            names += (names.empty() ? "" : ", ") + b.name;
        error_ = "--can names " + std::to_string(options_.canInterfaces.size()) +
                 " interface(s) but the configuration has " + std::to_string(layout.buses.size()) + " bus(es) (" +
                 names + "): give one per bus, in that order";
        return false;
    }
    std::vector<can::CanTransport*> transports;
    std::string backend = loopback ? "loopback buses to needlesteer rig-sim (" : "SocketCAN (";
    for (std::size_t i = 0; i < layout.buses.size(); ++i) {
        const rig::BusLayout& b = layout.buses[i];
        std::string e;
        if (loopback) {
            auto t = std::make_unique<can::LoopbackTransport>();
            can::LoopbackOptions lo;
            lo.directory = options_.busDirectory;
            e = t->open(b.interface, lo);
            hw->transports.push_back(std::move(t));
        } else {
            auto t = std::make_unique<can::SocketCanTransport>();
            can::SocketCanOptions so;
            so.fd = b.fd;
            e = t->open(options_.canInterfaces[i], so);
            hw->transports.push_back(std::move(t));
        }
        if (!e.empty()) {
            error_ = "bus " + b.name + ": " + e;
            return false;
        }
        transports.push_back(hw->transports.back().get());
        backend += (i ? ", " : "") + b.name + " on " + hw->transports.back()->name();
    }
    try {
        rig::RigStackOptions ro;
        ro.timeMode = options_.timeMode;
        ro.realTimeScheduling = options_.realTimeScheduling;
        ro.tracePath = options_.tracePath;
        hw->stack = std::make_unique<rig::RigStack>(config, layout, transports, hw->clock, ro);
    } catch (const std::exception& e) {
        error_ = e.what();
        return false;
    }
    if (!hw->stack->boot()) {
        error_ = "boot failed: " + hw->stack->error();
        return false;
    }
    startRecording(hw->stack->loop(), config);
    const RtSetupStatus rt = hw->stack->start();
    if (rt.warning[0] != '\0') std::fprintf(stderr, "needlesteer-console: %s\n", rt.warning.data());
    hw_ = std::move(hw);
    controller_ = std::make_unique<ConsoleController>(hw_->stack->loop());
    controller_->setLimits(hw_->stack->cycle().config());
    controller_->setRecording(recording_.get());
    controller_->setBackendName(backend + ")");
    controller_->setGuidanceParams(guidanceParamsFrom(hw_->stack->cycle().config()));
    controller_->attach(&window_);
    if (hand_) hand_->hide(); // the operator's hand is the real master here
    connectDiagnostics();
    controller_->poll();
    controller_->start();
    return true;
}

void ConsoleRuntime::connectDiagnostics()
{
    if (!diagnostics_) {
        auto* dock = new QDockWidget(tr("Diagnostics"), &window_);
        dock->setObjectName(QStringLiteral("diagnosticsDock"));
        diagnostics_ = new DiagnosticsPanel(dock);
        dock->setWidget(diagnostics_);
        window_.addEngineerDock(dock, Qt::BottomDockWidgetArea);
    }
    diagnostics_->attach(rigStack());
    // Traces go beside the session files (the running session's folder), never the working directory.
    std::string traceFolder =
        options_.session.directory.empty() ? SessionRecording::defaultDirectory() : options_.session.directory;
    if (recording_ && !recording_->path().empty())
        traceFolder = std::filesystem::absolute(recording_->path()).parent_path().string();
    diagnostics_->setTraceFolder(QString::fromStdString(traceFolder));
    DiagnosticsPanel* panel = diagnostics_;
    ConsoleController* controller = controller_.get();
    connect(controller, &ConsoleController::polled, panel,
            [panel, controller] { panel->update(controller->snapshot()); });
}

void ConsoleRuntime::stop()
{
    if (!controller_ && !sim_ && !hw_) return;
    emit stopping();
    if (controller_) controller_->stop();
    if (diagnostics_) diagnostics_->attach(nullptr);
    QObject::disconnect(handConnection_);
    if (sim_) sim_->stop();
    if (hw_) {
        hw_->stack->stop();
        hw_->stack->rig().deactivate(); // the drives disabled rather than left to the heartbeat timeout
    }
    if (recording_) recording_->finish(); // the loop has stopped: drains the rest, writes the result
    controller_.reset();
    recording_.reset();
    sim_.reset();
    hw_.reset();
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
