#pragma once
// The master's constants: a 3-DOF spherical parallel mechanism with four redundantly actuated
// sub-chains (the paper's Fig. 1-3, KINEMATICS.md). Validated once on load, then const.
// All angles in radians, lengths in metres. fromJson() is defined in needlesteer_config
// (core/config/geometry_json.cpp): this target compiles no JSON code.
#include "core/config/json_reader.hpp"

#include <array>
#include <string>

namespace ns {

/// Bounds the "master" section's reader applies (inclusive, in the file's units); validate() adds
/// the exclusive ones.
namespace master_limits {
inline constexpr double kTwistMinDeg = 0.0, kTwistMaxDeg = 180.0;
inline constexpr double kGammaLimitDeg = 360.0;
inline constexpr double kOffsetLimitDeg = 360.0;
} // namespace master_limits

struct MasterChainGeometry {
    double alpha01 = 0;       ///< twist between S_0 and S_1
    double alpha12 = 0;       ///< twist between S_1 and S_2
    double alpha23 = 0;       ///< twist between S_2 and S_3
    double alpha34 = 0;       ///< twist between S_3 and S_4 (platform axis)
    double gamma01 = 0;       ///< base-side edge displacement angle
    double gamma34 = 0;       ///< platform-side edge displacement angle
    int elbow = 1;            ///< assembly branch: sign(sin psi2), +1 or -1
    double encoderOffset = 0; ///< phi1 = encoderDirection * encoderAngle + encoderOffset
    int encoderDirection = 1; ///< +1 or -1

    bool operator==(const MasterChainGeometry&) const = default;
};

struct MasterGeometry {
    std::array<MasterChainGeometry, 4> chains{};
    double workspaceTiltLimit = 0; ///< rad, the tilt the master must reach (default 50 deg)
    double workspaceRollLimit = 0; ///< rad, |roll| the master must reach (default 60 deg)
    double handleStroke = 0;       ///< m, insertion handle travel (default 0.130)

    /// The default geometry of KINEMATICS.md.
    static MasterGeometry defaults();
    /// Reads the "master" section; throws ConfigError naming the field and the reason,
    /// including a geometry for which the home pose (R = I) is unreachable.
    static MasterGeometry fromJson(const JsonReader& master);
    /// Checks ranges and that the home pose is reachable on every chain's branch; throws ConfigError.
    void validate(const std::string& path = "master") const;

    /// Joint angle phi1 of chain m from its encoder angle, and back.
    double jointFromEncoder(int chain, double encoderAngle) const;
    double encoderFromJoint(int chain, double jointAngle) const;

    bool operator==(const MasterGeometry&) const = default;
};

} // namespace ns
