#pragma once
// The plan (issue 12): the entry point on the skin (where the slave's RCM sits) and the target,
// in image (LPS) and robot (the slave's base frame) coordinates, and its check against the
// slave's workspace and a critical structure: the pose that points the needle from the entry at
// the target, its leg lengths and the insertion depth, or the limit it breaks and by how much.
// Metres and radians inside; millimetres and degrees only in describe()'s text.
#include "core/imaging/registration.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "core/planning/segment_geometry.hpp"
#include "core/procedure/procedure.hpp"

#include <optional>
#include <string>

namespace ns::planning {

struct Plan {
    Vec3 entryLps = Vec3::Zero(), targetLps = Vec3::Zero();     ///< m, image (LPS)
    Vec3 entryRobot = Vec3::Zero(), targetRobot = Vec3::Zero(); ///< m, the slave's base frame
    /// The target as the slave sees it when its RCM sits on the entry point (the base frame's axes).
    Vec3 targetFromRcm() const { return targetRobot - entryRobot; }
};
/// The plan of an entry and a target picked on the image, mapped to the robot by the registration.
Plan planFromImage(const imaging::RigidTransform& imageToRobot, const Vec3& entryLps, const Vec3& targetLps);

/// Why a plan is refused, in the order checkPlan tests them.
enum class PlanLimit : std::uint8_t {
    None,            ///< reachable and clear of the structure
    NotFinite,       ///< an input is NaN or infinite
    AtEntryPoint,    ///< the target is the entry point
    Tilt,            ///< the direction is outside the slave's tilt cone (rad)
    InsertionStroke, ///< the target is deeper than the needle's stroke (m)
    Roll,            ///< the kept roll is beyond the slave's roll limit (rad)
    PlateDistance,   ///< the plate distance is outside [plateDistanceMin, plateDistanceMax] (m)
    LegStroke,       ///< a leg is outside [legMin, legMax] (m; `leg` says which)
    Clearance        ///< the path passes the structure's wall closer than the margin (m)
};
const char* toString(PlanLimit l);

/// The least distance of the path entry -> target from the structure's wall.
struct PlanClearance {
    bool checked = false;                 ///< a structure was given
    std::string structure;                ///< its name
    double distance = 0;                  ///< m from the wall (negative: the path crosses the structure)
    double alongPath = 0;                 ///< m from the entry point to where the least distance occurs
    Vec3 pointOnPath = Vec3::Zero();      ///< m, robot frame
    Vec3 pointOnStructure = Vec3::Zero(); ///< m, robot frame, on the structure's axis
    double margin = 0;                    ///< m, the least distance allowed
};

struct PlanCheck {
    PlanLimit limit = PlanLimit::None;
    double value = 0;         ///< the quantity that breaks the limit (rad or m, see PlanLimit)
    double threshold = 0;     ///< the limit it breaks (the bound crossed)
    double excess = 0;        ///< how far beyond the limit (> 0 when refused), same unit
    int leg = -1;             ///< LegStroke: which leg (0..3)
    SlavePose pose{};         ///< the pose that points the needle at the target (valid when finite)
    Vec4 legs = Vec4::Zero(); ///< m, its leg lengths
    double depth = 0;         ///< m, insertion depth from the entry point to the target
    PlanClearance clearance{};
    bool ok() const { return limit == PlanLimit::None; }
};

struct PlanCheckOptions {
    double roll = 0;                     ///< rad, the roll kept (mu3)
    std::optional<double> plateDistance; ///< m; default the slave's nominal, as the procedure drives it
};

/// The pose (tilt angles mu1, mu2 pointing the needle axis from the entry at the target, the roll
/// kept, the plate distance), its leg lengths, the depth, and the clearance from `structure` (robot
/// frame; none: not checked). Refused, first failing: non-finite input, target at the entry, tilt
/// cone, insertion stroke (checkReach), roll, plate distance, leg stroke (solveSlaveInverse), the
/// clearance below procedure.clearanceMargin.
PlanCheck checkPlan(const Plan& plan, const SlaveGeometry& slave, const ProcedureConfig& procedure,
                    const Capsule* structure = nullptr, const PlanCheckOptions& options = {});

/// "reachable, 8.5 mm clear of vessel" or the reason: the limit, the value, the limit and by how
/// much, in mm and degrees ("tilt 31.0 deg is beyond the tilt limit 25.0 deg by 6.0 deg").
std::string describe(const PlanCheck& check);

} // namespace ns::planning
