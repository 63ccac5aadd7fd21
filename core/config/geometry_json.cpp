// The geometry sections of the configuration ("master", "slave") read into the kinematics'
// constants. Here, not in core/kinematics, so that the kinematics target needs Eigen only.
#include "core/config/json_checks.hpp"
#include "core/kinematics/master_geometry.hpp"
#include "core/kinematics/slave_geometry.hpp"

#include <string_view>
#include <vector>

namespace ns {

using namespace master_limits;

MasterGeometry MasterGeometry::fromJson(const JsonReader& master)
{
    MasterGeometry g;
    allowOnlyKeys(master, {"workspace_tilt_deg", "workspace_roll_deg", "handle_stroke_mm", "chains"});
    g.workspaceTiltLimit = master.angleDeg("workspace_tilt_deg", 0, 90);
    g.workspaceRollLimit = master.angleDeg("workspace_roll_deg", 0, 180);
    g.handleStroke = master.lengthMm("handle_stroke_mm", 0, 1000);
    master.array("chains", 4);
    for (std::size_t i = 0; i < 4; ++i) {
        const JsonReader c = master.element("chains", i);
        allowOnlyKeys(c, {"alpha01_deg", "alpha12_deg", "alpha23_deg", "alpha34_deg", "gamma01_deg", "gamma34_deg",
                          "elbow", "encoder_offset_deg", "encoder_direction"});
        MasterChainGeometry& k = g.chains[i];
        k.alpha01 = c.angleDeg("alpha01_deg", kTwistMinDeg, kTwistMaxDeg);
        k.alpha12 = c.angleDeg("alpha12_deg", kTwistMinDeg, kTwistMaxDeg);
        k.alpha23 = c.angleDeg("alpha23_deg", kTwistMinDeg, kTwistMaxDeg);
        k.alpha34 = c.angleDeg("alpha34_deg", kTwistMinDeg, kTwistMaxDeg);
        k.gamma01 = c.angleDeg("gamma01_deg", -kGammaLimitDeg, kGammaLimitDeg);
        k.gamma34 = c.angleDeg("gamma34_deg", -kGammaLimitDeg, kGammaLimitDeg);
        k.elbow = static_cast<int>(c.integer("elbow", -1, 1));
        if (k.elbow == 0) c.fail("elbow", "value 0 must be +1 or -1");
        k.encoderOffset = c.angleDeg("encoder_offset_deg", -kOffsetLimitDeg, kOffsetLimitDeg);
        k.encoderDirection = static_cast<int>(c.integer("encoder_direction", -1, 1));
        if (k.encoderDirection == 0) c.fail("encoder_direction", "value 0 must be +1 or -1");
    }
    g.validate(master.path());
    return g;
}

namespace {

/// One key of the "slave" section: a length (mm in the file) or an angle (deg), its range in the
/// file's unit. Read in this order, so a missing or bad key is named in this order.
struct SlaveKey {
    const char* key;
    double SlaveGeometry::*field;
    bool angle;
    double min, max;
};
constexpr SlaveKey kSlaveKeys[] = {
    {"base_radius_mm", &SlaveGeometry::baseRadius, false, 1, 1000},
    {"top_radius_mm", &SlaveGeometry::topRadius, false, 1, 1000},
    {"base_offset_deg", &SlaveGeometry::baseOffset, true, 0, 90},
    {"top_offset_deg", &SlaveGeometry::topOffset, true, 0, 90},
    {"tilt_limit_deg", &SlaveGeometry::tiltLimit, true, 0, 80},
    {"roll_limit_deg", &SlaveGeometry::rollLimit, true, 0, 90},
    {"plate_distance_min_mm", &SlaveGeometry::plateDistanceMin, false, 0, 1000},
    {"plate_distance_max_mm", &SlaveGeometry::plateDistanceMax, false, 0, 1000},
    {"plate_distance_nominal_mm", &SlaveGeometry::plateDistanceNominal, false, 0, 1000},
    {"leg_min_mm", &SlaveGeometry::legMin, false, 0, 1000},
    {"leg_max_mm", &SlaveGeometry::legMax, false, 0, 1000},
    {"needle_stroke_mm", &SlaveGeometry::needleStroke, false, 0, 1000},
    {"needle_length_mm", &SlaveGeometry::needleLength, false, 0, 1000},
};

} // namespace

SlaveGeometry SlaveGeometry::fromJson(const JsonReader& slave)
{
    std::vector<std::string_view> known;
    for (const SlaveKey& k : kSlaveKeys)
        known.push_back(k.key);
    allowOnlyKeys(slave, known);
    SlaveGeometry g;
    for (const SlaveKey& k : kSlaveKeys)
        g.*k.field = k.angle ? slave.angleDeg(k.key, k.min, k.max) : slave.lengthMm(k.key, k.min, k.max);
    g.finalize();
    g.validate(slave.path());
    return g;
}

} // namespace ns
