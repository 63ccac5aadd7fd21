#pragma once
// The simulated 1-DOF needle force sensor (node 0x16, TPDO only): on every SYNC it sends the
// axial force in mN (true force from the phantom + bias + deterministic Gaussian noise,
// saturated at its range) and a status word: bit 0 overload (|F| > range), bit 1 sensor fault,
// bits 8-15 a rolling counter. Fault hooks: forced overload, sensor fault (invalid value
// INT32_MIN with the fault bit: a "NaN"), frozen counter (stale data), stop sending.
// EMCY 0xFF01 on entering overload, 0xFF02 on a sensor fault, 0x0000 when they clear.
#include "hardware/sim/sim_node.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <cstdint>

namespace ns::sim {

struct ForceSensorParams {
    double range = 20;       ///< N
    double noiseRms = 0.005; ///< N
    double bias = 0.02;      ///< N
    std::uint64_t seed = 0x5eed;
};

class SimForceSensor final : public SimNode {
public:
    static constexpr std::int32_t kInvalidValue = INT32_MIN;

    SimForceSensor(std::string name, std::uint8_t id, const ForceSensorParams& params);

    /// The true axial force on the needle now (N, positive resisting insertion).
    void setTrueForce(double force) { trueForce_ = force; }
    double trueForce() const { return trueForce_; }
    /// The last value sent (N), after bias, noise and saturation.
    double lastReading() const { return lastReading_; }

    void setForcedOverload(bool on) { forcedOverload_ = on; }
    void setSensorFault(bool on) { sensorFault_ = on; }
    void setCounterFrozen(bool on) { counterFrozen_ = on; }
    std::uint8_t counter() const { return counter_; }
    std::uint64_t samplesSent() const { return samples_; }

protected:
    void onSync(std::int64_t nowNs) override;
    void onResetApplication() override;

private:
    ForceSensorParams params_;
    GaussianNoise noise_;
    double trueForce_ = 0;
    double lastReading_ = 0;
    bool forcedOverload_ = false, sensorFault_ = false, counterFrozen_ = false;
    bool overloadReported_ = false, faultReported_ = false;
    std::uint8_t counter_ = 0;
    std::uint64_t samples_ = 0;
};

} // namespace ns::sim
