#pragma once
// The slave's constants: a 4-DOF parallel mechanism (four UPS legs and a central PS leg) that
// tilts, rolls and advances a needle about a remote centre of motion (KINEMATICS.md, "Slave").
// Metres and radians.
#include "core/config/json_reader.hpp"
#include "core/kinematics/rotations.hpp"

#include <array>

namespace ns {

struct SlaveGeometry {
    double baseRadius = 0;   ///< r_b, m (default 0.060)
    double topRadius = 0;    ///< r_t, m (default 0.040)
    double baseOffset = 0;   ///< mu_b, rad (default 30 deg)
    double topOffset = 0;    ///< mu_t, rad (default 60 deg)
    double tiltLimit = 0;    ///< rad (default 25 deg)
    double rollLimit = 0;    ///< rad (default 30 deg)
    double plateDistanceMin = 0, plateDistanceMax = 0, plateDistanceNominal = 0; ///< d range, m
    double legMin = 0, legMax = 0; ///< leg stroke limits, m
    double needleStroke = 0;       ///< m (default 0.080)
    double needleLength = 0;       ///< m, length of needle past the RCM at full stroke (default 0.080)

    std::array<Vec3, 4> baseJoints{}; ///< b_i in the base (RCM) frame, derived by finalize()
    std::array<Vec3, 4> topJoints{};  ///< t_i in the top-plate frame, derived by finalize()

    static SlaveGeometry defaults();
    /// Reads the "slave" section; throws ConfigError naming the field and the reason.
    static SlaveGeometry fromJson(const JsonReader& slave);
    /// Computes the joint positions from radii and offsets.
    void finalize();
    void validate(const std::string& path = "slave") const;
};

} // namespace ns
