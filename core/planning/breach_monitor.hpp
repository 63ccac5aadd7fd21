#pragma once
// The breach warning's measurement (issue 12): the needle tip's distance to a critical
// structure's wall, each cycle, against a warning and a hold distance. Real-time safe: update()
// neither allocates nor locks (the structure is set before the loop runs). Metres.
#include "core/planning/segment_geometry.hpp"
#include "core/procedure/procedure.hpp"

#include <cstdint>

namespace ns::planning {

enum class BreachLevel : std::uint8_t {
    Clear,   ///< farther than the warning distance (or no structure)
    Warning, ///< within the warning distance
    Hold     ///< within the hold distance: latched until reset() (the needle must stop)
};
const char* toString(BreachLevel l);

struct BreachConfig {
    double warning = 0.003;     ///< m, warn within this distance of the wall (key breach_warning_mm)
    double hold = 0.0015;       ///< m, hold the needle within this distance (key breach_hold_mm; < warning)
    double hysteresis = 0.0005; ///< m, a warning ends beyond warning + hysteresis (no chatter on noise)
};

/// The distances of the procedure's configuration (breach_warning_mm, breach_hold_mm).
inline BreachConfig breachConfigOf(const ProcedureConfig& p)
{
    BreachConfig c;
    c.warning = p.breachWarning;
    c.hold = p.breachHold;
    return c;
}

class BreachMonitor {
public:
    explicit BreachMonitor(const BreachConfig& config = {}) : config_(config) {}
    /// The structure (robot frame); the level and the least distance start again.
    void setStructure(const Capsule& c);
    /// The same without the name (real-time safe: the control cycle's SetStructure command).
    void setStructure(const Vec3& from, const Vec3& to, double radius);
    void clearStructure();
    /// One cycle: the tip (m, robot frame) -> the level. No allocation.
    BreachLevel update(const Vec3& tip);
    /// One cycle: the needle's shaft, the segment base..tip (m, robot frame; the control cycle's
    /// base is the RCM, where the needle enters), against the structure -> the level. No allocation.
    BreachLevel updateShaft(const Vec3& base, const Vec3& tip);
    /// Re-arms a latched hold (the needle retracted, the operator acknowledged); the least
    /// distance starts again.
    void reset();
    /// Re-arms a latched hold, keeping the least distance and the counts (the supervisor released
    /// its needle hold).
    void rearm() { level_ = BreachLevel::Clear; }

    BreachLevel level() const { return level_; }
    double distance() const { return distance_; }        ///< m, the last update's (negative: inside; NaN: none yet)
    double minDistance() const { return minDistance_; }  ///< m, the least since construction / reset
    std::uint32_t warnings() const { return warnings_; } ///< times a warning began
    std::uint32_t holds() const { return holds_; }       ///< times a hold latched
    bool hasStructure() const { return hasStructure_; }
    const BreachConfig& config() const { return config_; }

private:
    BreachLevel classify(double distance);

    BreachConfig config_;
    Vec3 from_ = Vec3::Zero(), to_ = Vec3::Zero();
    double radius_ = 0;
    bool hasStructure_ = false;
    BreachLevel level_ = BreachLevel::Clear;
    double distance_ = 0, minDistance_ = 1e9;
    std::uint32_t warnings_ = 0, holds_ = 0;
};

} // namespace ns::planning
