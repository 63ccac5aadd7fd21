#include "app/console/igtl_link.hpp"

namespace ns::app {

namespace {
constexpr std::size_t kMaxPending = 16;
}

IgtlLink::IgtlLink(const ControlLoop& loop, igtl::ServerConfig config, igtl::PlanWorkspace workspace)
    : loop_(loop), workspace_(std::move(workspace)),
      server_(std::move(config), [this](std::vector<std::uint8_t>& out) { produce(out); })
{
}

IgtlLink::~IgtlLink()
{
    server_.stop();
}

Status IgtlLink::start()
{
    return server_.start();
}

void IgtlLink::produce(std::vector<std::uint8_t>& out)
{
    const ControlSnapshot snap = loop_.snapshot();
    feed_.encode(snap, out);
    review(snap);
}

void IgtlLink::review(const ControlSnapshot& snap)
{
    for (auto& r : server_.takeReceived()) {
        const igtl::PlanReview verdict = igtl::reviewPlan(r.message, snap, &workspace_);
        std::vector<std::uint8_t> reply;
        igtl::encodeStatus(reply, r.message.header.device, snap.sample.time, verdict.reply);
        server_.sendTo(r.clientId, std::move(reply));
        std::lock_guard lock(mutex_);
        if (!verdict.acceptable) {
            ++plansRefused_;
            continue;
        }
        if (pending_.size() >= kMaxPending) pending_.pop_front();
        pending_.push_back({r.clientId, snap.sample.time, std::move(r.message)});
    }
}

IgtlLinkStats IgtlLink::stats() const
{
    IgtlLinkStats s;
    s.server = server_.stats();
    std::lock_guard lock(mutex_);
    s.plansRefused = plansRefused_;
    s.plansPending = pending_.size();
    return s;
}

std::vector<ReceivedPlan> IgtlLink::pendingPlans() const
{
    std::lock_guard lock(mutex_);
    return {pending_.begin(), pending_.end()};
}

} // namespace ns::app
