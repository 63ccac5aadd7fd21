#pragma once
// What the plan review panel (ui/plan_review_panel) shows: the plans received over OpenIGTLink
// and held for the clinician, and the last ones refused on arrival with the reason
// (app/console/plan_review fills it). Plain data, no Qt.
#include <cstdint>
#include <string>
#include <vector>

namespace ns::ui {

struct PlanRow {
    std::uint64_t id = 0;
    std::string sender;   ///< the peer's address, "127.0.0.1:40512"
    std::string type;     ///< TargetToRobot, TargetToImage, POINT, ImageToRobot
    std::string target;   ///< "(12.0, -3.0, 45.0) mm" in the robot frame, or what a registration is
    std::string check;    ///< "reachable, ..." or the limit; a refused row: "Refused: <reason>: <why>"
    bool refused = false; ///< refused on arrival (out of the workspace, wrong step, ...): shown, never applied
    bool operator==(const PlanRow&) const = default;
};

struct PlanReviewViewState {
    std::vector<PlanRow> plans; ///< held, oldest first, then the last plans refused on arrival (refused)
    bool applyAllowed = false;  ///< the procedure is in step Set the target
    std::string note;           ///< the last decision, or why a plan cannot be applied now
    bool operator==(const PlanReviewViewState&) const = default;
};

} // namespace ns::ui
