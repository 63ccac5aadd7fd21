#include "app/console/console_stack.hpp"

#include "app/console/console_controller.hpp"
#include "app/console/guidance.hpp"
#include "app/console/igtl_link.hpp"
#include "app/console/plan_review.hpp"
#include "core/config/config_error.hpp"
#include "core/text/number_text.hpp"
#include "hardware/can/loopback_transport.hpp"
#include "hardware/can/socketcan_transport.hpp"
#include "hardware/rig/rig_stack.hpp"
#include "hardware/sim/sim_stack.hpp"

namespace ns::app {

/// The hardware backend: the buses' transports and the console's stack over them.
struct ConsoleStack::Hardware {
    can::MonotonicClock clock;
    std::vector<std::unique_ptr<can::CanTransport>> transports;
    std::unique_ptr<rig::RigStack> stack;
};

namespace {

/// The loop's rate as the status panel names it: "1 kHz", "500 Hz" (loop.rate_hz, not a literal).
std::string loopRateText(double period)
{
    const double hz = 1.0 / period;
    return hz >= 1000 ? formatDecimal(hz / 1000, 4) + " kHz" : formatDecimal(hz, 4) + " Hz";
}

/// Opens bus `b`'s transport: its loopback bus, or else the SocketCAN interface `iface`; an Error
/// "bus NAME" with the transport's reason when it cannot.
Result<std::unique_ptr<can::CanTransport>> openBus(const rig::BusLayout& b, const ConsoleStackOptions& options,
                                                   bool loopback, const std::string& iface)
{
    Status opened;
    std::unique_ptr<can::CanTransport> out;
    if (loopback) {
        auto t = std::make_unique<can::LoopbackTransport>();
        can::LoopbackOptions lo;
        lo.directory = options.busDirectory;
        opened = t->open(b.interface, lo);
        out = std::move(t);
    } else {
        auto t = std::make_unique<can::SocketCanTransport>();
        can::SocketCanOptions so;
        so.fd = b.fd;
        opened = t->open(iface, so);
        out = std::move(t);
    }
    if (!opened.ok()) return Error{"bus " + b.name, opened.error().message()};
    return out;
}

std::string busCountMismatch(std::size_t given, const rig::RigLayout& layout)
{
    std::string names;
    for (const auto& b : layout.buses)
        names += (names.empty() ? "" : ", ") + b.name;
    return "--can names " + std::to_string(given) + " interface(s) but the configuration has " +
           std::to_string(layout.buses.size()) + " bus(es) (" + names + "): give one per bus, in that order";
}

} // namespace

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

ConsoleStack::ConsoleStack(ConsoleStackOptions options) : options_(std::move(options)) {}

ConsoleStack::~ConsoleStack()
{
    stop();
}

ControlLoop* ConsoleStack::loop() const
{
    rig::RigStack* s = rigStack();
    return s ? &s->loop() : nullptr;
}

rig::RigStack* ConsoleStack::rigStack() const
{
    if (sim_) return &sim_->consoleStack();
    if (hw_) return hw_->stack.get();
    return nullptr;
}

Status ConsoleStack::start(const Json& config)
{
    stop();
    warnings_.clear();
    handle0_ = 0;
    return options_.canInterfaces.empty() ? startSimulated(config) : startHardware(config);
}

template <class Stack> void ConsoleStack::startLoop(Stack& stack, const Json& config, std::string backend)
{
    // Before the loop starts: the recorder becomes the consumer of the loop's rings.
    if (options_.record) {
        recording_ = std::make_unique<SessionRecording>(stack.loop(), config, options_.session);
        if (!recording_->start()) warnings_.push_back("not recording: " + recording_->error());
    }
    const RtSetupStatus rt = stack.start();
    if (rt.warning[0] != '\0') warnings_.emplace_back(rt.warning.data());
    controller_ = std::make_unique<ConsoleController>(stack.loop());
    controller_->setLimits(stack.cycle().config());
    controller_->setBackendName(backend);
    controller_->setGuidanceParams(guidanceParamsFrom(stack.cycle().config()));
    controller_->setRecording(recording_.get());
    startIgtl(stack.loop(), stack.cycle().config());
    if (igtl_) {
        planReview_ = std::make_unique<PlanReview>(*igtl_, *controller_, recording_.get());
        ConsoleController* c = controller_.get();
        PlanReview* review = planReview_.get();
        QObject::connect(c, &ConsoleController::polled, review, [c, review] { review->poll(c->snapshot()); });
        IgtlLink* link = igtl_.get();
        c->setStatusSource([link](ui::StatusViewState& st) { link->fillStatus(st); });
    }
}

void ConsoleStack::startIgtl(const ControlLoop& loop, const ControlCycleConfig& cycle)
{
    if (options_.igtl.empty()) return;
    igtl::ServerConfig config;
    config.rateHz = options_.igtlRateHz;
    if (const Status s = igtl::parseHostPort(options_.igtl, config); !s.ok()) {
        warnings_.push_back("OpenIGTLink off: " + s.error().message());
        return;
    }
    auto link =
        std::make_unique<IgtlLink>(loop, config, igtl::PlanWorkspace{cycle.slave, cycle.control.procedure.steps});
    if (const Status s = link->start(); !s.ok()) {
        warnings_.push_back("OpenIGTLink off: " + s.error().message());
        return;
    }
    for (const std::string& w : link->warnings())
        warnings_.push_back(w);
    igtl_ = std::move(link);
}

Status ConsoleStack::startSimulated(const Json& config)
{
    sim::SimStackOptions so;
    so.timeMode = options_.timeMode;
    so.realTimeScheduling = options_.realTimeScheduling;
    so.tracePath = options_.tracePath;
    Result<std::unique_ptr<sim::SimStack>> made = sim::SimStack::create(config, so);
    if (!made) return made.error();
    sim_ = std::move(*made);
    if (Status booted = sim_->boot(); !booted.ok()) {
        sim_.reset();
        return booted;
    }
    handle0_ = sim_->simRig().groundTruth().handlePosition; // before the loop runs
    startLoop(*sim_, config, "simulated rig (real-time loop, " + loopRateText(sim_->period()) + ")");
    return {};
}

Status ConsoleStack::startHardware(const Json& config)
{
    auto hw = std::make_unique<Hardware>();
    Result<rig::RigLayout> parsed = configResult([&] { return rig::RigLayout::fromJson(config); });
    if (!parsed) return parsed.error();
    const rig::RigLayout& layout = *parsed;
    const bool loopback = options_.canInterfaces.size() == 1 && options_.canInterfaces.front() == "loopback";
    if (!loopback && options_.canInterfaces.size() != layout.buses.size()) {
        return Error{{}, busCountMismatch(options_.canInterfaces.size(), layout)};
    }
    std::vector<can::CanTransport*> transports;
    std::string backend = loopback ? "loopback buses to needlesteer rig-sim (" : "SocketCAN (";
    for (std::size_t i = 0; i < layout.buses.size(); ++i) {
        const rig::BusLayout& b = layout.buses[i];
        auto bus = openBus(b, options_, loopback, loopback ? std::string() : options_.canInterfaces[i]);
        if (!bus.ok()) return bus.error();
        hw->transports.push_back(std::move(*bus));
        transports.push_back(hw->transports.back().get());
        backend += (i ? ", " : "") + b.name + " on " + hw->transports.back()->name();
    }
    rig::RigStackOptions ro;
    ro.timeMode = options_.timeMode;
    ro.realTimeScheduling = options_.realTimeScheduling;
    ro.tracePath = options_.tracePath;
    Result<std::unique_ptr<rig::RigStack>> stack = rig::RigStack::create(config, layout, transports, hw->clock, ro);
    if (!stack) return stack.error();
    hw->stack = std::move(*stack);
    if (Status booted = hw->stack->boot(); !booted.ok()) return booted;
    hw_ = std::move(hw);
    startLoop(*hw_->stack, config, backend + ")");
    return {};
}

void ConsoleStack::stop()
{
    if (!active()) return;
    if (controller_) controller_->setStatusSource({});
    planReview_.reset();
    igtl_.reset(); // its thread reads the loop's snapshot
    if (controller_) controller_->stop();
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

std::string ConsoleStack::restartRefusal() const
{
    if (!controller_ || !isEngaged(controller_->snapshot().state)) return {};
    return std::string("the robot is engaged (") + toString(controller_->snapshot().state) +
           "): disengage before the rig restarts with a new configuration";
}

void ConsoleStack::setOperatorNotes(const std::string& notes)
{
    options_.session.operatorNotes = notes;
    if (recording_) recording_->setOperatorNotes(notes);
}

} // namespace ns::app
