#include "hardware/rig/rig_stack.hpp"

#include "core/config/config_error.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>
#include <cmath>

namespace ns::rig {

std::string tracePathFor(const std::string& path, const std::string& bus, std::size_t index)
{
    if (index == 0) return path;
    // The first bus writes FILE, the others FILE with the bus name before the extension.
    const auto dot = path.find_last_of('.');
    const auto slash = path.find_last_of('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + "." + bus;
    return path.substr(0, dot) + "." + bus + path.substr(dot);
}

namespace {

/// The loop's thread options: the configured loop, the options' time mode, speed, spin margin
/// and scheduling; an Error when they are outside what PeriodicThread runs.
Result<PeriodicThreadOptions> loopOptions(const ControlCycleConfig& cycle, const RigStackOptions& options)
{
    PeriodicThreadOptions po = cycle.control.loop.threadOptions();
    po.timeMode = options.timeMode;
    if (options.timeMode == LoopTimeMode::RealTime)
        po.rateHz = std::min(PeriodicThreadOptions::kMaxRateHz, po.rateHz * options.speed);
    if (options.spinMargin >= 0) po.spinMargin = options.spinMargin;
    if (!options.realTimeScheduling) {
        po.realTime.schedFifo = false;
        po.realTime.lockMemory = false;
    }
    if (const Status valid = validate(po); !valid) {
        // The configuration's rate is in range (its reader checks it): only --speed can push it out.
        if (valid.error().what == "rate")
            return Error{"speed",
                         "the loop rate " + valid.error().why + " (speed " + formatDecimal(options.speed) + ")"};
        return valid.error();
    }
    return po;
}

} // namespace

Result<std::unique_ptr<RigStack>> RigStack::create(const Json& config, RigLayout layout,
                                                   std::vector<can::CanTransport*> transports,
                                                   const can::BusClock& clock, RigStackOptions options)
{
    const Result<ControlCycleConfig> cycle = configResult([&] { return controlCycleConfigFromJson(config); });
    if (!cycle) return cycle.error();
    const Result<PeriodicThreadOptions> loop = loopOptions(*cycle, options);
    if (!loop) return loop.error();
    const std::string tracePath = options.tracePath;
    std::unique_ptr<RigStack> stack(
        new RigStack(*cycle, std::move(layout), std::move(transports), clock, std::move(options)));
    if (!tracePath.empty())
        if (Status armed = stack->startTrace(tracePath); !armed.ok()) return armed.error();
    stack->makeLoop(*loop);
    return stack;
}

RigStack::RigStack(const ControlCycleConfig& cycle, RigLayout layout, std::vector<can::CanTransport*> transports,
                   const can::BusClock& clock, RigStackOptions options)
    : options_(std::move(options)), monitorRing_(std::make_unique<can::FrameMonitorRing>())
{
    std::vector<can::CanTransport*> chain;
    std::vector<can::MonitorTransport*> monitors;
    for (std::size_t i = 0; i < transports.size() && i < layout.buses.size(); ++i) {
        const BusLayout& b = layout.buses[i];
        can::MonitorBusInfo info;
        info.index = static_cast<std::uint8_t>(i);
        info.name = b.name;
        info.fd = b.fd;
        info.nominalBitrate = b.nominalBitrate;
        info.dataBitrate = b.dataBitrate;
        monitors_.push_back(std::make_unique<can::MonitorTransport>(*transports[i], clock, info, monitorRing_.get()));
        monitors.push_back(monitors_.back().get());
        can::TracingOptions to;
        to.interface = b.interface;
        to.clock = options_.traceClock;
        to.blockWhenFull = options_.traceWaitsForWriter;
        tracing_.push_back(std::make_unique<can::TracingTransport>(*monitors_.back(), to));
        chain.push_back(tracing_.back().get());
    }
    rig_ = std::make_unique<CanopenRig>(std::move(layout), chain, clock, options_.rig);
    rig_->setMonitors(monitors);
    cycle_ = std::make_unique<ControlCycle>(cycle);
}

void RigStack::makeLoop(PeriodicThreadOptions po)
{
    // On real buses the drives quick-stop when the console's heartbeat pauses for 3 of its
    // periods (30 ms by default); locking a GUI process's memory takes longer than that, so it is
    // done here, before the boot, rather than by the loop's thread between the boot and its first
    // cycle. MCL_FUTURE keeps later allocations locked; a refusal is left to the thread to report.
    if (po.timeMode == LoopTimeMode::RealTime && po.realTime.lockMemory) {
        RtRequest lockOnly = po.realTime;
        lockOnly.schedFifo = false;
        lockOnly.cpu = -1;
        if (applyRealTimeSettings(lockOnly).memoryLocked) po.realTime.lockMemory = false;
    }
    loop_ = std::make_unique<ControlLoop>(*rig_, *cycle_, po);
}

RigStack::~RigStack()
{
    stop();
    stopTrace();
}

Status RigStack::boot()
{
    cycle_->powerOn(0);
    if (rig_->configure() != RigResult::Ok || rig_->activate() != RigResult::Ok) {
        cycle_->bootComplete(0, false);
        return Error{"boot failed", rig_->lastError()};
    }
    cycle_->bootComplete(0, true);
    return {};
}

RtSetupStatus RigStack::start()
{
    return loop_->start();
}

void RigStack::stop()
{
    if (loop_) {
        loop_->requestStop();
        loop_->join();
    }
}

Status RigStack::startTrace(const std::string& path)
{
    stopTrace();
    for (std::size_t i = 0; i < tracing_.size(); ++i) {
        const std::string& bus = rig_->layout().buses[i].name;
        if (Status armed = tracing_[i]->arm(tracePathFor(path, bus, i)); !armed.ok()) {
            stopTrace();
            return armed;
        }
    }
    return {};
}

void RigStack::stopTrace()
{
    for (auto& t : tracing_)
        t->disarm();
}

TraceStatus RigStack::traceStatus() const
{
    TraceStatus s;
    for (const auto& t : tracing_) {
        const can::TraceStats ts = t->traceStats();
        s.armed = s.armed || ts.armed;
        s.written += ts.written;
        s.overflow += ts.overflow;
        s.writeErrors += ts.writeErrors;
        if (!t->path().empty()) s.files.push_back(t->path());
    }
    return s;
}

std::vector<can::TracingTransport*> RigStack::traces() const
{
    std::vector<can::TracingTransport*> out;
    for (const auto& t : tracing_)
        out.push_back(t.get());
    return out;
}

std::vector<can::MonitorTransport*> RigStack::monitors() const
{
    std::vector<can::MonitorTransport*> out;
    for (const auto& m : monitors_)
        out.push_back(m.get());
    return out;
}

} // namespace ns::rig
