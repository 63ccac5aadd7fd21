#pragma once
// The console's OpenIGTLink link (issue 13): hardware/igtl's server, fed on its own thread from
// the loop's snapshot (ControlLoop::snapshot(), a seqlock read: never the loop thread), with the
// received plans reviewed there (igtl::reviewPlan). A plan is never a command: a refused one is
// answered with a STATUS carrying the reason; an acceptable one (well formed, in the planning
// step, its target in the robot frame inside the workspace) is answered "awaiting-confirm" and
// handed to the clinician's review (app/console/plan_review: takePlans()), who alone can apply
// it. Nothing here moves the robot.
//
// Frames: "Robot" is the slave's base frame (RCM at the origin). "Image" on the wire is the
// navigation side's patient frame, RAS as in 3D Slicer: a TargetToImage or POINT target is mapped
// to the robot by the current registration (setRegistration: a received ImageToRobot the
// clinician applied, or the console's own image registration, its LPS frame turned to RAS), and
// refused "no-registration" when there is none. The registration in use is streamed as
// TRANSFORM ImageToRobot.
#include "core/rt/control_loop.hpp"
#include "core/text/result.hpp"
#include "hardware/igtl/igtl_feed.hpp"
#include "hardware/igtl/igtl_server.hpp"
#include "ui/view_state.hpp"

#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace ns::app {

/// What a received plan is.
enum class PlanKind : std::uint8_t { TargetToRobot, TargetToImage, Point, ImageToRobot };
/// "TargetToRobot", "TargetToImage", "POINT", "ImageToRobot".
const char* toString(PlanKind k);

/// A plan received from the navigation side, as reviewed on arrival.
struct ReceivedPlan {
    std::uint64_t id = 0; ///< 1, 2, ... in the order received
    std::uint64_t clientId = 0;
    std::string peer; ///< the sender's address, "127.0.0.1:40512"
    double time = 0;  ///< s, the session time it arrived at
    PlanKind kind = PlanKind::TargetToRobot;
    std::string device;             ///< the message's device name
    bool hasTarget = false;         ///< TargetToRobot, TargetToImage, POINT (a refused TargetToRobot: as received)
    Vec3 target = Vec3::Zero();     ///< m, robot frame (mapped through the registration)
    igtl::Transform imageToRobot{}; ///< ImageToRobot: the registration received (RAS -> robot, m)
    std::string check;              ///< the workspace check: "reachable, ..." or the limit; "" when none
    bool refused = false;           ///< refused at once (reply says why); else held for the clinician
    igtl::StatusMessage reply;      ///< what the sender was answered on arrival
};

struct IgtlLinkStats {
    igtl::ServerStats server;
    std::uint64_t plansReceived = 0; ///< plan messages (TRANSFORM TargetTo*/ImageToRobot, POINT)
    std::uint64_t plansRefused = 0;  ///< refused on arrival (malformed, wrong step, out of workspace, ...)
    std::uint64_t notPlans = 0;      ///< other messages, answered "not-a-plan"
};

class IgtlLink {
public:
    /// `workspace`: what a received target is checked against (igtl::reviewPlan, planning::checkPlan).
    IgtlLink(const ControlLoop& loop, igtl::ServerConfig config, igtl::PlanWorkspace workspace = {});
    ~IgtlLink();
    IgtlLink(const IgtlLink&) = delete;
    IgtlLink& operator=(const IgtlLink&) = delete;

    /// Listens ("OpenIGTLink server 127.0.0.1:18944: cannot listen: Address already in use").
    Status start();
    std::uint16_t port() const { return server_.port(); }
    const std::vector<std::string>& warnings() const { return server_.warnings(); }
    IgtlLinkStats stats() const;
    /// The status panel's link lines (status.link) from stats().
    void fillStatus(ui::StatusViewState& status) const;
    /// The plans reviewed since the last call (refused and held), oldest first; at most 64 wait
    /// (older ones are dropped). Any thread.
    std::vector<ReceivedPlan> takePlans();
    /// The image (RAS) -> robot registration targets in the image frame are mapped through and
    /// ImageToRobot streams; none: they are refused "no-registration". Any thread.
    void setRegistration(std::optional<igtl::Transform> rasToRobot);
    std::optional<igtl::Transform> registration() const;
    /// Sends `status` (device `device`) to one client: the clinician's answer. Any thread.
    void reply(std::uint64_t clientId, const std::string& device, const igtl::StatusMessage& status);

private:
    void produce(std::vector<std::uint8_t>& out); // the server's thread
    void review(const ControlSnapshot& snap);
    /// The robot-frame target of an acceptable plan and its check; a refusal replaces `verdict`.
    void locate(const igtl::Message& m, ReceivedPlan& p, igtl::PlanReview& verdict);

    const ControlLoop& loop_;
    igtl::SnapshotFeed feed_;
    igtl::PlanWorkspace workspace_;
    std::string address_; // "HOST:PORT" as listened on (before server_: read from the config it takes)
    igtl::IgtlServer server_;
    mutable std::mutex mutex_; // guards plans_, registration_ and the counters
    std::deque<ReceivedPlan> plans_;
    std::optional<igtl::Transform> registration_;
    std::uint64_t nextId_ = 1, plansReceived_ = 0, plansRefused_ = 0, notPlans_ = 0;
};

/// The console's image registration (LPS, m -> robot) as the link's image frame (RAS -> robot).
igtl::Transform rasToRobotFromLps(const Eigen::Matrix3d& rotation, const Vec3& translation);

} // namespace ns::app
