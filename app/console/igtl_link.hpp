#pragma once
// The console's OpenIGTLink link (issue 13): hardware/igtl's server, fed on its own thread from
// the loop's snapshot (ControlLoop::snapshot(), a seqlock read: never the loop thread), with the
// received plans reviewed there (igtl::reviewPlan). A plan is never a command: a refused one is
// answered with a STATUS carrying the reason; an acceptable one (well formed, in the planning
// step) is answered "awaiting-confirm" and waits in pendingPlans() for the clinician, who
// alone can apply it. Nothing here moves the robot.
#include "core/rt/control_loop.hpp"
#include "core/text/result.hpp"
#include "hardware/igtl/igtl_feed.hpp"
#include "hardware/igtl/igtl_server.hpp"

#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ns::app {

/// A plan received from the navigation side, waiting for the clinician.
struct ReceivedPlan {
    std::uint64_t clientId = 0;
    double time = 0; ///< s, the session time it arrived at
    igtl::Message message;
};

struct IgtlLinkStats {
    igtl::ServerStats server;
    std::uint64_t plansRefused = 0;
    std::uint64_t plansPending = 0; ///< waiting now
};

class IgtlLink {
public:
    /// `workspace`: what a received robot-frame target is checked against (igtl::reviewPlan).
    IgtlLink(const ControlLoop& loop, igtl::ServerConfig config, igtl::PlanWorkspace workspace = {});
    ~IgtlLink();
    IgtlLink(const IgtlLink&) = delete;
    IgtlLink& operator=(const IgtlLink&) = delete;

    /// Listens ("OpenIGTLink server 127.0.0.1:18944: cannot listen: Address already in use").
    Status start();
    std::uint16_t port() const { return server_.port(); }
    const std::vector<std::string>& warnings() const { return server_.warnings(); }
    IgtlLinkStats stats() const;
    /// The plans waiting for the clinician, oldest first (at most 16; older ones are dropped).
    std::vector<ReceivedPlan> pendingPlans() const;

private:
    void produce(std::vector<std::uint8_t>& out); // the server's thread
    void review(const ControlSnapshot& snap);

    const ControlLoop& loop_;
    igtl::SnapshotFeed feed_;
    igtl::PlanWorkspace workspace_;
    igtl::IgtlServer server_;
    mutable std::mutex mutex_; // guards pending_, plansRefused_
    std::deque<ReceivedPlan> pending_;
    std::uint64_t plansRefused_ = 0;
};

} // namespace ns::app
