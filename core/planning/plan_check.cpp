#include "core/planning/plan_check.hpp"

#include "core/procedure/reach.hpp"
#include "core/text/number_text.hpp"

#include <cmath>

namespace ns::planning {
namespace {

void refuse(PlanCheck& c, PlanLimit limit, double value, double threshold, double excess)
{
    c.limit = limit;
    c.value = value;
    c.threshold = threshold;
    c.excess = excess;
}

/// The pose whose needle axis (R z, out of the body) is opposite the direction entry -> target.
SlavePose aimedPose(const Vec3& targetFromRcm, double roll, double plateDistance)
{
    // R z = (sin mu2, -sin mu1 cos mu2, cos mu1 cos mu2) for R = Rx(mu1) Ry(mu2) Rz(mu3).
    const Vec3 axis = -targetFromRcm.normalized();
    SlavePose p;
    p.mu = Vec3(std::atan2(-axis.y(), axis.z()), std::asin(std::clamp(axis.x(), -1.0, 1.0)), roll);
    p.d = plateDistance;
    return p;
}

/// The limit solveSlaveInverse reported, with the value and the bound crossed.
void refuseSlave(PlanCheck& c, const SlaveInverseResult& inv, const SlaveGeometry& g)
{
    const SlavePose& p = c.pose;
    switch (inv.status) {
    case SlaveStatus::TiltLimit:
        refuse(c, PlanLimit::Tilt, tiltOf(p.mu), g.tiltLimit, tiltOf(p.mu) - g.tiltLimit);
        return;
    case SlaveStatus::RollLimit: {
        const double roll = std::abs(eulerXyzFromMatrix(eulerXyz(p.mu))[2]);
        refuse(c, PlanLimit::Roll, roll, g.rollLimit, roll - g.rollLimit);
        return;
    }
    case SlaveStatus::DistanceLimit: {
        const double bound = p.d > g.plateDistanceMax ? g.plateDistanceMax : g.plateDistanceMin;
        refuse(c, PlanLimit::PlateDistance, p.d, bound, std::abs(p.d - bound));
        return;
    }
    case SlaveStatus::LegStroke: {
        const double len = inv.legs[inv.failedLeg];
        const double bound = len > g.legMax ? g.legMax : g.legMin;
        refuse(c, PlanLimit::LegStroke, len, bound, std::abs(len - bound));
        c.leg = inv.failedLeg;
        return;
    }
    default: refuse(c, PlanLimit::NotFinite, 0, 0, 0); return;
    }
}

void checkClearance(PlanCheck& c, const Plan& plan, const Capsule& s, double margin)
{
    const SegmentClosest cl = closestBetweenSegments(plan.entryRobot, plan.targetRobot, s.from, s.to);
    PlanClearance& out = c.clearance;
    out.checked = true;
    out.structure = s.name;
    out.distance = cl.distance - s.radius;
    out.alongPath = cl.s * c.depth;
    out.pointOnPath = cl.onA;
    out.pointOnStructure = cl.onB;
    out.margin = margin;
    if (c.ok() && out.distance < margin) refuse(c, PlanLimit::Clearance, out.distance, margin, margin - out.distance);
}

} // namespace

Plan planFromImage(const imaging::RigidTransform& imageToRobot, const Vec3& entryLps, const Vec3& targetLps)
{
    Plan p;
    p.entryLps = entryLps;
    p.targetLps = targetLps;
    p.entryRobot = imageToRobot.apply(entryLps);
    p.targetRobot = imageToRobot.apply(targetLps);
    return p;
}

const char* toString(PlanLimit l)
{
    switch (l) {
    case PlanLimit::None: return "none";
    case PlanLimit::NotFinite: return "not-finite";
    case PlanLimit::AtEntryPoint: return "at-entry-point";
    case PlanLimit::Tilt: return "tilt-limit";
    case PlanLimit::InsertionStroke: return "insertion-stroke";
    case PlanLimit::Roll: return "roll-limit";
    case PlanLimit::PlateDistance: return "plate-distance";
    case PlanLimit::LegStroke: return "leg-stroke";
    case PlanLimit::Clearance: return "clearance";
    }
    return "unknown";
}

PlanCheck checkPlan(const Plan& plan, const SlaveGeometry& slave, const ProcedureConfig& procedure,
                    const Capsule* structure, const PlanCheckOptions& options)
{
    PlanCheck c;
    const double plate = options.plateDistance.value_or(slave.plateDistanceNominal);
    const Vec3 t = plan.targetFromRcm();
    const bool finite =
        plan.entryRobot.allFinite() && plan.targetRobot.allFinite() && std::isfinite(options.roll) &&
        std::isfinite(plate) &&
        (!structure || (structure->from.allFinite() && structure->to.allFinite() && std::isfinite(structure->radius)));
    if (!finite) {
        refuse(c, PlanLimit::NotFinite, 0, 0, 0);
        return c;
    }
    c.depth = t.norm();
    // The procedure's own reach check: the same answer as its PlanConfirmed guard.
    const ReachCheck reach = checkReach(t, procedure);
    if (reach.limit == ReachCheck::Limit::AtEntryPoint) {
        refuse(c, PlanLimit::AtEntryPoint, 0, 0, 0);
        return c;
    }
    c.pose = aimedPose(t, options.roll, plate);
    const SlaveInverseResult inv = solveSlaveInverse(slave, c.pose);
    c.legs = inv.legs;
    if (reach.limit == ReachCheck::Limit::Tilt) {
        refuse(c, PlanLimit::Tilt, reach.value, reach.threshold, reach.value - reach.threshold);
    } else if (reach.limit == ReachCheck::Limit::Stroke) {
        refuse(c, PlanLimit::InsertionStroke, reach.value, reach.threshold, reach.value - reach.threshold);
    } else if (inv.status != SlaveStatus::Ok) {
        refuseSlave(c, inv, slave);
    }
    if (structure) checkClearance(c, plan, *structure, procedure.clearanceMargin);
    return c;
}

std::string describe(const PlanCheck& c)
{
    const auto mm = [](double m) { return formatFixed(m * 1e3, 2) + " mm"; };
    const auto deg = [](double rad) { return formatFixed(rad2deg(rad), 2) + " deg"; };
    const PlanClearance& cl = c.clearance;
    const std::string clear = cl.checked ? ", " + mm(cl.distance) + " clear of " + cl.structure + " (margin " +
                                               mm(cl.margin) + ", at " + mm(cl.alongPath) + " along the path)"
                                         : "";
    switch (c.limit) {
    case PlanLimit::None: return "reachable" + clear;
    case PlanLimit::NotFinite: return "not-finite: an entry, target, roll or plate distance is not a finite number";
    case PlanLimit::AtEntryPoint: return "at-entry-point: the target is the entry point";
    case PlanLimit::Tilt:
        return "tilt-limit: the direction entry -> target is " + deg(c.value) +
               " from the slave's axis, beyond the "
               "tilt limit " +
               deg(c.threshold) + " by " + deg(c.excess);
    case PlanLimit::InsertionStroke:
        return "insertion-stroke: the target is " + mm(c.value) + " from the entry point, beyond the needle's stroke " +
               mm(c.threshold) + " by " + mm(c.excess);
    case PlanLimit::Roll:
        return "roll-limit: roll " + deg(c.value) + " is beyond the roll limit " + deg(c.threshold) + " by " +
               deg(c.excess);
    case PlanLimit::PlateDistance:
        return "plate-distance: " + mm(c.value) + " is outside the plate distance range by " + mm(c.excess) +
               " (bound " + mm(c.threshold) + ")";
    case PlanLimit::LegStroke:
        return "leg-stroke: leg " + std::to_string(c.leg + 1) + " would be " + mm(c.value) +
               ", outside its stroke by " + mm(c.excess) + " (bound " + mm(c.threshold) + ")";
    case PlanLimit::Clearance:
        return "clearance: the path passes " + mm(c.value) + " from the wall of " + cl.structure + " at " +
               mm(cl.alongPath) + " along the path, " + mm(c.excess) + " inside the margin " + mm(c.threshold);
    }
    return "unknown";
}

} // namespace ns::planning
