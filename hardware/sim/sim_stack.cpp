#include "hardware/sim/sim_stack.hpp"

#include <cmath>

namespace ns::sim {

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
    for (auto& e : endpoints_)
        transports.push_back(e.get());
    rig::RigStackOptions ro;
    ro.timeMode = options_.timeMode;
    ro.speed = options_.speed;
    ro.tracePath = options_.tracePath;
    ro.traceClock = clock_.get(); // sent and received frames on the simulated time line
    ro.traceWaitsForWriter = options_.timeMode == LoopTimeMode::Simulated;
    ro.realTimeScheduling = options_.realTimeScheduling;
    ro.spinMargin = options_.spinMargin;
    ro.rig.idle = [this] { advanceWorld(); };
    stack_ = std::make_unique<rig::RigStack>(config_, sim_->layout(), transports, *clock_, ro);
    stack_->loop().setBeforeCycle([this](const CycleInfo&) {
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

Status SimStack::boot()
{
    return stack_->boot();
}

RtSetupStatus SimStack::start()
{
    return stack_->start();
}

void SimStack::stop()
{
    if (stack_) stack_->stop();
}

} // namespace ns::sim
