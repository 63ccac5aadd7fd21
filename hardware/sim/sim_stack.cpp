#include "hardware/sim/sim_stack.hpp"

#include <cmath>

namespace ns::sim {

std::string tracePathFor(const std::string& path, const std::string& bus, std::size_t index)
{
    if (index == 0) return path;
    // The first bus writes FILE, the others FILE with the bus name before the extension.
    const auto dot = path.find_last_of('.');
    const auto slash = path.find_last_of('/');
    if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return path + "." + bus;
    return path.substr(0, dot) + "." + bus + path.substr(dot);
}

SimStack::SimStack(const Json& config, SimStackOptions options) : config_(config), options_(std::move(options))
{
    clock_ = std::make_shared<can::ManualClock>();
    SimRigOptions so;
    so.clock = clock_;
    so.seed = options_.seed;
    sim_ = std::make_unique<SimRig>(options_.rigConfig.is_null() ? config_ : options_.rigConfig, so);
    period_ = sim_->layout().period;
    endpoints_ = sim_->connectConsole();
    std::vector<can::CanTransport*> transports;
    for (std::size_t i = 0; i < endpoints_.size(); ++i) {
        can::CanTransport* t = endpoints_[i].get();
        if (!options_.tracePath.empty()) {
            can::TracingOptions to;
            to.interface = sim_->layout().buses[i].interface;
            to.clock = clock_.get(); // sent and received frames on the simulated time line
            // As fast as possible, the loop outruns the writer: wait for it rather than lose lines.
            to.blockWhenFull = options_.timeMode == LoopTimeMode::Simulated;
            tracing_.push_back(std::make_unique<can::TracingTransport>(
                *t, tracePathFor(options_.tracePath, sim_->layout().buses[i].name, i), to));
            t = tracing_.back().get();
        }
        transports.push_back(t);
    }
    rig::CanopenRigOptions ro;
    ro.idle = [this] { advanceWorld(); };
    rig_ = std::make_unique<rig::CanopenRig>(sim_->layout(), transports, *clock_, ro);
    cycle_ = std::make_unique<ControlCycle>(controlCycleConfigFromJson(config_));

    PeriodicThreadOptions po = cycle_->config().control.loop.threadOptions();
    po.timeMode = options_.timeMode;
    if (options_.timeMode == LoopTimeMode::RealTime)
        po.rateHz = std::min(PeriodicThreadOptions::kMaxRateHz, po.rateHz * options_.speed);
    if (options_.spinMargin >= 0) po.spinMargin = options_.spinMargin;
    if (!options_.realTimeScheduling) {
        po.realTime.schedFifo = false;
        po.realTime.lockMemory = false;
    }
    loop_ = std::make_unique<ControlLoop>(*rig_, *cycle_, po);
    loop_->setBeforeCycle([this](const CycleInfo&) {
        advanceWorld();
        if (world_) world_(sim_->simTime());
    });
}

SimStack::~SimStack()
{
    stop();
}

void SimStack::advanceWorld()
{
    const auto periodNs = static_cast<std::int64_t>(std::llround(period_ * 1e9));
    clock_->advance(periodNs / 2);
    sim_->step(period_);
    clock_->advance(periodNs - periodNs / 2);
}

bool SimStack::boot()
{
    cycle_->powerOn(0);
    if (rig_->configure() != RigResult::Ok || rig_->activate() != RigResult::Ok) {
        error_ = rig_->lastError();
        cycle_->bootComplete(0, false);
        return false;
    }
    cycle_->bootComplete(0, true);
    return true;
}

RtSetupStatus SimStack::start()
{
    return loop_->start();
}

void SimStack::stop()
{
    if (loop_) {
        loop_->requestStop();
        loop_->join();
    }
}

std::vector<can::TracingTransport*> SimStack::traces() const
{
    std::vector<can::TracingTransport*> out;
    for (const auto& t : tracing_)
        out.push_back(t.get());
    return out;
}

} // namespace ns::sim
