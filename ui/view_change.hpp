#pragma once
// Draw on change (issue 15): whether a new view state differs from the one a 3D view last rendered
// by more than the view can show. Angles by 0.02 deg (a 100 mm needle's tip moves 0.035 mm) and
// lengths by 0.01 mm: at the console's view sizes a pixel is 0.3-0.7 mm of scene (the slave's
// close-up inset about 0.1 mm), so a change below these is below a pixel; anything discrete (limit
// bits, handle state, the plan, the trajectory's epoch) counts at once. The overlay texts are the
// scenes' own business (their TextRefresh counts a changed text).
#include "ui/view_state.hpp"

#include <cmath>

namespace ns::ui {

inline constexpr double kVisibleAngle = 0.02 * 3.14159265358979323846 / 180.0; ///< rad
inline constexpr double kVisibleLength = 1e-5;                                 ///< m

inline bool visiblyDifferent(const Vec3& a, const Vec3& b, double tolerance)
{
    return ((a - b).cwiseAbs().array() > tolerance).any();
}

inline bool visiblyDifferent(const SlaveViewState& a, const SlaveViewState& b)
{
    if (a.legLimitMask != b.legLimitMask || a.targetSet != b.targetSet || a.trajectoryEpoch != b.trajectoryEpoch)
        return true;
    if (visiblyDifferent(a.mu, b.mu, kVisibleAngle) || visiblyDifferent(a.target, b.target, kVisibleLength))
        return true;
    if (std::abs(a.plateDistance - b.plateDistance) > kVisibleLength ||
        std::abs(a.needleDepth - b.needleDepth) > kVisibleLength)
        return true;
    for (std::size_t i = 0; i < a.legLength.size(); ++i)
        if (std::abs(a.legLength[i] - b.legLength[i]) > kVisibleLength) return true;
    return false;
}

inline bool visiblyDifferent(const MasterViewState& a, const MasterViewState& b)
{
    if (a.state != b.state || a.encoderInconsistent != b.encoderInconsistent) return true;
    if (visiblyDifferent(a.mu, b.mu, kVisibleAngle) || std::abs(a.handlePosition - b.handlePosition) > kVisibleLength)
        return true;
    for (std::size_t i = 0; i < a.phi.size(); ++i)
        if (std::abs(a.phi[i] - b.phi[i]) > kVisibleAngle) return true;
    return false;
}

} // namespace ns::ui
