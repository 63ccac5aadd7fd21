#pragma once
// The clinician's review of the plans received over OpenIGTLink (issue 13; Qt Core, GUI thread):
// the plans the link held (app/console/igtl_link: well formed, in the planning step, inside the
// workspace) wait here until the clinician applies or rejects one (ui/plan_review_panel's
// buttons). Apply is possible only in step SetTargetAndEntry: a target is set exactly as typing it
// would (ConsoleController::setTarget, so the procedure's own checks run); an ImageToRobot becomes
// the registration image targets are mapped through. Nothing else happens: the operator still
// engages, aligns and inserts. The sender is answered with a STATUS: "applied", "rejected"
// ("rejected by clinician") or "stale" (the procedure left the planning step before a decision).
// A plan refused on arrival (out of the workspace, wrong step, malformed) is shown too, with the
// reason, below the held ones (the last 8): the clinician sees what was sent and why it was not held.
// Every received plan and its fate (held, applied, rejected, stale, refused on arrival with the
// reason) goes into the session (SessionRecording::recordNavigation).
#include "app/console/igtl_link.hpp"
#include "core/text/result.hpp"
#include "ui/plan_review_state.hpp"

#include <QObject>
#include <deque>
#include <optional>
#include <vector>

namespace ns::app {

class ConsoleController;
class SessionRecording;

enum class PlanDecision : std::uint8_t { Applied, Rejected, Stale, Refused };
const char* toString(PlanDecision d); ///< "applied", "rejected", "stale", "refused"

class PlanReview : public QObject {
    Q_OBJECT
public:
    /// `recording` may be null (not recording). All must outlive this object.
    PlanReview(IgtlLink& link, ConsoleController& controller, SessionRecording* recording, QObject* parent = nullptr);

    /// Takes the link's new plans and stales the held ones once the step left SetTargetAndEntry.
    void poll(const ControlSnapshot& snapshot);
    /// Applies held plan `id`: an Error (nothing done) when it is not held or the step is not SetTargetAndEntry.
    Status apply(std::uint64_t id);
    /// Rejects held plan `id` ("rejected by clinician"); an Error when it is not held.
    Status reject(std::uint64_t id);
    /// The console's own image registration (LPS -> robot), used when no received one was applied.
    void setConsoleRegistration(std::optional<igtl::Transform> rasToRobot);

    const std::vector<ReceivedPlan>& held() const { return held_; }
    const ui::PlanReviewViewState& viewState() const { return view_; }

signals:
    void changed();     ///< viewState() changed
    void planArrived(); ///< a new plan is held for the clinician

private:
    void decide(const ReceivedPlan& p, PlanDecision d, const std::string& reason, std::uint16_t code);
    void record(const std::string& text);
    void updateView();
    void updateRegistration();

    IgtlLink& link_;
    ConsoleController& controller_;
    SessionRecording* recording_;
    std::vector<ReceivedPlan> held_;
    std::deque<ui::PlanRow> refused_; // the last kShownRefusals refused on arrival, oldest first
    static constexpr std::size_t kShownRefusals = 8;
    ControlSnapshot snapshot_{};
    std::optional<igtl::Transform> received_, console_; // registrations
    std::string note_;
    ui::PlanReviewViewState view_;
};

/// "(12.0, -3.0, 45.0) mm" from metres.
std::string millimetres(const Vec3& m);

} // namespace ns::app
