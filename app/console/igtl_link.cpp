#include "app/console/igtl_link.hpp"

#include "core/planning/plan_check.hpp"

#include <algorithm>
#include <cctype>

namespace ns::app {

namespace {

constexpr std::size_t kMaxWaiting = 64;

std::optional<PlanKind> planKindOf(const igtl::Header& h)
{
    if (h.type == "POINT") return PlanKind::Point;
    if (h.type != "TRANSFORM") return std::nullopt;
    if (h.device == "TargetToRobot") return PlanKind::TargetToRobot;
    if (h.device == "TargetToImage") return PlanKind::TargetToImage;
    if (h.device == "ImageToRobot") return PlanKind::ImageToRobot;
    return std::nullopt;
}

Vec3 apply(const igtl::Transform& t, const Vec3& p)
{
    Vec3 out;
    for (int i = 0; i < 3; ++i) {
        const auto row = static_cast<std::size_t>(3 * i);
        out[i] = t.rotation[row] * p.x() + t.rotation[row + 1] * p.y() + t.rotation[row + 2] * p.z() +
                 t.translationM[static_cast<std::size_t>(i)];
    }
    return out;
}

bool namedTarget(const std::string& name)
{
    std::string lower(name);
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
    return lower == "target";
}

/// The POINT's target: the element named "Target", or its only element.
Result<Vec3> pointTarget(const igtl::Message& m)
{
    const auto points = igtl::decodePoints(m);
    if (!points.ok()) return points.error();
    for (const igtl::PointElement& e : *points)
        if (namedTarget(e.name)) return Vec3(e.positionM[0], e.positionM[1], e.positionM[2]);
    if (points->size() == 1) {
        const auto& p = points->front().positionM;
        return Vec3(p[0], p[1], p[2]);
    }
    return Error{"POINT '" + m.header.device + "'",
                 std::to_string(points->size()) + " points and none named Target: which one is the target is unknown"};
}

igtl::PlanReview refusal(std::uint16_t code, const char* name, std::string why)
{
    return {false, {code, 0, name, std::move(why)}};
}

} // namespace

const char* toString(PlanKind k)
{
    switch (k) {
    case PlanKind::TargetToRobot: return "TargetToRobot";
    case PlanKind::TargetToImage: return "TargetToImage";
    case PlanKind::Point: return "POINT";
    case PlanKind::ImageToRobot: return "ImageToRobot";
    }
    return "?";
}

igtl::Transform rasToRobotFromLps(const Eigen::Matrix3d& rotation, const Vec3& translation)
{
    // p_lps = diag(-1, -1, 1) p_ras: the first two columns of the rotation change sign.
    igtl::Transform t;
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            t.rotation[static_cast<std::size_t>(3 * i + j)] = rotation(i, j) * (j < 2 ? -1.0 : 1.0);
        t.translationM[static_cast<std::size_t>(i)] = translation[i];
    }
    return t;
}

IgtlLink::IgtlLink(const ControlLoop& loop, igtl::ServerConfig config, igtl::PlanWorkspace workspace)
    : loop_(loop), workspace_(std::move(workspace)), address_(config.host),
      server_(std::move(config), [this](std::vector<std::uint8_t>& out) { produce(out); })
{
}

IgtlLink::~IgtlLink()
{
    server_.stop();
}

Status IgtlLink::start()
{
    Status s = server_.start();
    if (s.ok()) address_ += ":" + std::to_string(server_.port());
    return s;
}

void IgtlLink::fillStatus(ui::StatusViewState& status) const
{
    const IgtlLinkStats s = stats();
    ui::LinkView& l = status.link;
    l.enabled = true;
    l.address = address_;
    l.clients = s.server.clients;
    l.sent = s.server.sent;
    l.dropped = s.server.dropped + s.server.postDropped;
    l.protocolClosed = s.server.protocolClosed;
    l.skipped = s.server.skipped;
    l.plansReceived = s.plansReceived;
    l.plansRefused = s.plansRefused;
}

void IgtlLink::produce(std::vector<std::uint8_t>& out)
{
    const ControlSnapshot snap = loop_.snapshot();
    feed_.setRegistration(registration());
    feed_.encode(snap, out);
    review(snap);
}

void IgtlLink::locate(const igtl::Message& m, ReceivedPlan& p, igtl::PlanReview& verdict)
{
    const std::string what = m.header.type + " '" + m.header.device + "'";
    Vec3 target = Vec3::Zero();
    if (p.kind == PlanKind::Point) {
        const Result<Vec3> t = pointTarget(m);
        if (!t.ok()) return void(verdict = refusal(igtl::kStatusInvalid, "malformed", t.error().message()));
        target = *t;
    } else {
        const Result<igtl::Transform> t = igtl::decodeTransform(m); // reviewPlan decoded it already
        if (!t.ok()) return void(verdict = refusal(igtl::kStatusInvalid, "malformed", t.error().message()));
        if (p.kind == PlanKind::ImageToRobot) return void(p.imageToRobot = *t);
        target = Vec3(t->translationM[0], t->translationM[1], t->translationM[2]);
    }
    if (p.kind != PlanKind::TargetToRobot) {
        const std::optional<igtl::Transform> reg = registration();
        if (!reg)
            return void(verdict = refusal(igtl::kStatusNotReady, "no-registration",
                                          what + " refused: the target is in the image frame and there is no "
                                                 "image-to-robot registration (send ImageToRobot, or register "
                                                 "the images in the console)"));
        target = apply(*reg, target);
    }
    p.hasTarget = true;
    p.target = target;
    planning::Plan plan; // the entry point is where the slave's RCM sits: the robot's origin
    plan.targetRobot = target;
    const planning::PlanCheck check = planning::checkPlan(plan, workspace_.slave, workspace_.procedure);
    p.check = planning::describe(check);
    if (!check.ok()) verdict = refusal(igtl::kStatusConfigError, "out-of-workspace", what + " refused: " + p.check);
}

void IgtlLink::review(const ControlSnapshot& snap)
{
    for (auto& r : server_.takeReceived()) {
        igtl::PlanReview verdict = igtl::reviewPlan(r.message, snap, &workspace_);
        const std::optional<PlanKind> kind = planKindOf(r.message.header);
        ReceivedPlan p;
        p.clientId = r.clientId;
        p.peer = r.peer;
        p.time = snap.sample.time;
        p.device = r.message.header.device;
        if (kind) p.kind = *kind;
        if (kind && verdict.acceptable) locate(r.message, p, verdict);
        if (kind == PlanKind::TargetToRobot && !verdict.acceptable && !p.hasTarget)
            if (const Result<igtl::Transform> t = igtl::decodeTransform(r.message); t.ok()) {
                p.hasTarget = true; // refused as it came (out of the workspace, wrong step): shown with the reason
                p.target = Vec3(t->translationM[0], t->translationM[1], t->translationM[2]);
            }
        std::vector<std::uint8_t> bytes;
        igtl::encodeStatus(bytes, r.message.header.device, snap.sample.time, verdict.reply);
        server_.sendTo(r.clientId, std::move(bytes));
        std::lock_guard lock(mutex_);
        if (!kind) {
            ++notPlans_;
            continue;
        }
        ++plansReceived_;
        p.id = nextId_++;
        p.refused = !verdict.acceptable;
        p.reply = std::move(verdict.reply);
        if (p.refused) ++plansRefused_;
        if (plans_.size() >= kMaxWaiting) plans_.pop_front();
        plans_.push_back(std::move(p));
    }
}

IgtlLinkStats IgtlLink::stats() const
{
    IgtlLinkStats s;
    s.server = server_.stats();
    std::lock_guard lock(mutex_);
    s.plansReceived = plansReceived_;
    s.plansRefused = plansRefused_;
    s.notPlans = notPlans_;
    return s;
}

std::vector<ReceivedPlan> IgtlLink::takePlans()
{
    std::lock_guard lock(mutex_);
    std::vector<ReceivedPlan> out(std::make_move_iterator(plans_.begin()), std::make_move_iterator(plans_.end()));
    plans_.clear();
    return out;
}

void IgtlLink::setRegistration(std::optional<igtl::Transform> rasToRobot)
{
    std::lock_guard lock(mutex_);
    registration_ = std::move(rasToRobot);
}

std::optional<igtl::Transform> IgtlLink::registration() const
{
    std::lock_guard lock(mutex_);
    return registration_;
}

void IgtlLink::reply(std::uint64_t clientId, const std::string& device, const igtl::StatusMessage& status)
{
    std::vector<std::uint8_t> bytes;
    igtl::encodeStatus(bytes, device, loop_.snapshot().sample.time, status);
    server_.sendTo(clientId, std::move(bytes));
}

} // namespace ns::app
