#include "app/console/plan_review.hpp"

#include "app/console/console_controller.hpp"
#include "app/console/session_recording.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>

namespace ns::app {

namespace {

std::string label(const ReceivedPlan& p)
{
    return "#" + std::to_string(p.id) + " " + toString(p.kind);
}

} // namespace

const char* toString(PlanDecision d)
{
    switch (d) {
    case PlanDecision::Applied: return "applied";
    case PlanDecision::Rejected: return "rejected";
    case PlanDecision::Stale: return "stale";
    case PlanDecision::Refused: return "refused";
    }
    return "?";
}

std::string millimetres(const Vec3& m)
{
    return "(" + formatFixed(m.x() * 1e3, 1) + ", " + formatFixed(m.y() * 1e3, 1) + ", " + formatFixed(m.z() * 1e3, 1) +
           ") mm";
}

PlanReview::PlanReview(IgtlLink& link, ConsoleController& controller, SessionRecording* recording, QObject* parent)
    : QObject(parent), link_(link), controller_(controller), recording_(recording)
{
    updateView();
}

void PlanReview::record(const std::string& text)
{
    if (recording_) recording_->recordNavigation(snapshot_.sample.time, text);
}

void PlanReview::poll(const ControlSnapshot& s)
{
    snapshot_ = s;
    bool arrived = false;
    for (ReceivedPlan& p : link_.takePlans()) {
        const std::string what = label(p) + " from " + p.peer;
        if (p.refused) {
            // The reply's "TRANSFORM 'X' refused: " is said already.
            std::string why = p.reply.message;
            if (const auto at = why.find(" refused: "); at != std::string::npos) why.erase(0, at + 10);
            record("navigation link " + what + " refused: " + p.reply.errorName + ": " + why);
            refused_.push_back({p.id, p.peer, toString(p.kind), p.hasTarget ? millimetres(p.target) : std::string("-"),
                                "Refused: " + p.reply.errorName + ": " + why, true});
            if (refused_.size() > kShownRefusals) refused_.pop_front();
            continue;
        }
        record("navigation link " + what + ": " +
               (p.hasTarget ? millimetres(p.target) + ", " + p.check : std::string("a registration")));
        held_.push_back(std::move(p));
        arrived = true;
    }
    if (s.step != ProcedureStep::SetTargetAndEntry && !held_.empty()) {
        const std::string why = std::string("the procedure left step SetTargetAndEntry (now ") + toString(s.step) +
                                ") before the clinician decided";
        for (const ReceivedPlan& p : std::vector<ReceivedPlan>(held_))
            decide(p, PlanDecision::Stale, why, igtl::kStatusNotReady);
        held_.clear();
        note_ = "Held plans went stale: " + why + ".";
    }
    updateView();
    if (arrived) emit planArrived();
}

Status PlanReview::apply(std::uint64_t id)
{
    const auto it = std::find_if(held_.begin(), held_.end(), [id](const ReceivedPlan& p) { return p.id == id; });
    if (it == held_.end()) return Error{"plan #" + std::to_string(id), "is not waiting for a decision"};
    const ProcedureStep step = controller_.snapshot().step;
    if (step != ProcedureStep::SetTargetAndEntry) {
        note_ = "A plan is applied only in step Set the target (now " + std::string(toString(step)) + ").";
        updateView();
        return Error{"plan " + label(*it), std::string("cannot be applied in step ") + toString(step)};
    }
    const ReceivedPlan p = *it;
    held_.erase(it);
    std::string what;
    if (p.kind == PlanKind::ImageToRobot) {
        received_ = p.imageToRobot;
        updateRegistration();
        what = "the image registration";
    } else {
        // The typed target's path: the procedure checks it and announces the plan.
        controller_.setTarget(p.target.x(), p.target.y(), p.target.z());
        what = "the target " + millimetres(p.target);
    }
    decide(p, PlanDecision::Applied, "applied by the clinician as " + what, igtl::kStatusOk);
    note_ = "Applied " + label(p) + " from " + p.peer + ": " + what + ".";
    updateView();
    return {};
}

Status PlanReview::reject(std::uint64_t id)
{
    const auto it = std::find_if(held_.begin(), held_.end(), [id](const ReceivedPlan& p) { return p.id == id; });
    if (it == held_.end()) return Error{"plan #" + std::to_string(id), "is not waiting for a decision"};
    const ReceivedPlan p = *it;
    held_.erase(it);
    decide(p, PlanDecision::Rejected, "rejected by clinician", igtl::kStatusAccessDenied);
    note_ = "Rejected " + label(p) + " from " + p.peer + ".";
    updateView();
    return {};
}

void PlanReview::setConsoleRegistration(std::optional<igtl::Transform> rasToRobot)
{
    console_ = std::move(rasToRobot);
    updateRegistration();
}

void PlanReview::updateRegistration()
{
    link_.setRegistration(received_ ? received_ : console_);
}

void PlanReview::decide(const ReceivedPlan& p, PlanDecision d, const std::string& reason, std::uint16_t code)
{
    const std::string what = std::string(p.kind == PlanKind::Point ? "POINT '" : "TRANSFORM '") + p.device + "'";
    link_.reply(p.clientId, p.device, {code, 0, toString(d), what + " " + reason});
    record("navigation link " + label(p) + " " + toString(d) + ": " + reason);
}

void PlanReview::updateView()
{
    ui::PlanReviewViewState v;
    v.applyAllowed = snapshot_.step == ProcedureStep::SetTargetAndEntry;
    v.note = note_;
    for (const ReceivedPlan& p : held_) {
        ui::PlanRow r;
        r.id = p.id;
        r.sender = p.peer;
        r.type = toString(p.kind);
        r.target = p.hasTarget ? millimetres(p.target) : "image-to-robot registration";
        r.check = p.hasTarget ? p.check : "applies to targets sent in the image frame";
        v.plans.push_back(std::move(r));
    }
    v.plans.insert(v.plans.end(), refused_.begin(), refused_.end());
    if (v == view_) return;
    view_ = std::move(v);
    emit changed();
}

} // namespace ns::app
