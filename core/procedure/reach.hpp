#pragma once
// Why a target is out of reach (the check behind PlanConfirmed's TargetUnreachable, with the
// limit and by how much), and the procedure's enum names read back from the event texts.
#include "core/procedure/procedure.hpp"

#include <string>

namespace ns {

struct ReachCheck {
    enum class Limit : std::uint8_t { None, NotFinite, AtEntryPoint, Stroke, Tilt };
    Limit limit = Limit::None; ///< None: reachable
    double value = 0;          ///< m (Stroke: distance from the RCM) or rad (Tilt: angle from -z)
    double threshold = 0;      ///< the limit it exceeds (needleStroke, tiltLimit)
    bool reachable() const { return limit == Limit::None; }
};
/// Within the needle's stroke and the slave's tilt cone (target relative to the RCM, m).
ReachCheck checkReach(const Vec3& targetFromRcm, const ProcedureConfig& config);

/// The enum value whose toString() is `name` (Count / None when there is none): the session's
/// event texts name triggers and refusals with toString().
ProcedureTrigger procedureTriggerNamed(const std::string& name);
ProcedureRefusal procedureRefusalNamed(const std::string& name);

} // namespace ns
