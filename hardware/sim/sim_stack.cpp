#include "hardware/sim/sim_stack.hpp"

#include <cmath>

namespace ns::sim {

SimStack::SimStack(const Json& config, SimStackOptions options)
    : config_(config), options_(std::move(options)), clock_(std::make_shared<can::ManualClock>())
{
}

Result<std::unique_ptr<SimStack>> SimStack::create(const Json& config, SimStackOptions options)
{
    std::unique_ptr<SimStack> s(new SimStack(config, std::move(options)));
    SimRigOptions so;
    so.clock = s->clock_;
    so.seed = s->options_.seed;
    Result<std::unique_ptr<SimRig>> sim =
        SimRig::create(s->options_.rigConfig.is_null() ? s->config_ : s->options_.rigConfig, so);
    if (!sim) return sim.error();
    s->sim_ = std::move(*sim);
    s->period_ = s->sim_->layout().period;
    s->endpoints_ = s->sim_->connectConsole();
    std::vector<can::CanTransport*> transports;
    for (auto& e : s->endpoints_)
        transports.push_back(e.get());
    rig::RigStackOptions ro;
    ro.timeMode = s->options_.timeMode;
    ro.speed = s->options_.speed;
    ro.tracePath = s->options_.tracePath;
    ro.traceClock = s->clock_.get(); // sent and received frames on the simulated time line
    ro.traceWaitsForWriter = s->options_.timeMode == LoopTimeMode::Simulated;
    ro.realTimeScheduling = s->options_.realTimeScheduling;
    ro.spinMargin = s->options_.spinMargin;
    SimStack* self = s.get();
    ro.rig.idle = [self] { self->advanceWorld(); };
    Result<std::unique_ptr<rig::RigStack>> stack =
        rig::RigStack::create(s->config_, s->sim_->layout(), transports, *s->clock_, ro);
    if (!stack) return stack.error();
    s->stack_ = std::move(*stack);
    s->stack_->loop().setBeforeCycle([self](const CycleInfo&) {
        self->advanceWorld();
        if (self->world_) self->world_(self->sim_->simTime());
    });
    return s;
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
