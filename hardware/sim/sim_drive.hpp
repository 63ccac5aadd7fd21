#pragma once
// Simulated CiA 402 drives on the CAN bus.
//  - SimCspDrive (slave legs, needle drive): cyclic synchronous position (each target reached by
//    linear interpolation over one communication cycle) with a first-order lag, velocity and
//    acceleration limits, software position limits (0x607D) and a following-error
//    fault (window 0x6065, EMCY 0x8611).
//  - SimCstDrive (master joints, handle): cyclic synchronous torque onto the simulated master;
//    position actual = the master's encoder.
// Both: RPDO (controlword + target) applied on SYNC, TPDO (statusword + position actual) sent on
// SYNC, modes of operation 0x6060 (enabling refused until the drive's mode is set), the abort
// connection option 0x6007 on loss of the console heartbeat (1 fault, 2 disable voltage,
// 3 quick stop), the quick stop option 0x605A (1..3: after the stop ramp the drive goes to
// Switch-on-disabled, so only an explicit re-enable moves it again; 5..8: it stays in Quick-
// stop-active, where 0x0F resumes it; the factory default here is 6, the console's boot writes
// 2), EMCY on faults and 0x0000 after a fault reset.
#include "hardware/sim/cia402_device.hpp"
#include "hardware/sim/sim_node.hpp"

#include <cstdint>

namespace ns::sim {

class SimMaster;

class SimDrive : public SimNode {
public:
    SimDrive(std::string name, std::uint8_t id, std::int8_t supportedMode);

    Cia402Device& device() { return device_; }
    const Cia402Device& device() const { return device_; }
    /// Fault injection: the drive faults with that EMCY code (default: continuous over-current).
    void injectFault(std::uint16_t emcyCode = 0x2310);
    std::uint16_t lastControlword() const { return lastControlword_; }
    std::int32_t lastTarget() const { return lastTarget_; }
    std::uint64_t rpdosApplied() const { return rpdosApplied_; }
    std::int8_t mode() const { return static_cast<std::int8_t>(od_.getSigned(canopen::od::kModesOfOperation)); }

protected:
    void onSync(std::int64_t nowNs) override;
    void onRpdo(const can::CanFrame& f) override;
    void onResetApplication() override;
    void onLeftOperational() override;
    void onConsoleHeartbeatLost(std::int64_t nowNs) override;
    std::uint32_t vetoWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t value) override;
    void onWritten(std::uint16_t index, std::uint8_t sub) override;

    /// The device's position actual, in counts.
    virtual std::int32_t positionCounts() const = 0;
    /// The target of the applied RPDO: counts (CSP) or per-mille torque (CST).
    virtual void applyTarget(std::int32_t target) = 0;
    /// Reports a fault: device -> fault reaction, EMCY.
    void fault(std::uint16_t emcyCode, std::uint8_t errorRegister);
    /// Call from step(): leaves Fault-reaction-active once the device has stopped.
    void faultReactionDone();
    /// Call from step() once the quick stop ramp is over: Switch-on-disabled unless 0x605A says stay.
    void quickStopDone();

    Cia402Device device_;
    std::int8_t supportedMode_;

private:
    bool pending_ = false;
    std::uint16_t pendingControlword_ = 0;
    std::int32_t pendingTarget_ = 0;
    std::uint16_t lastControlword_ = 0;
    std::int32_t lastTarget_ = 0;
    std::uint64_t rpdosApplied_ = 0;
};

struct CspDriveParams {
    double countsPerUnit = 1e6;                ///< counts per m
    double maxVelocity = 0.04;                 ///< m/s
    double maxAcceleration = 0.8;              ///< m/s^2 (also the quick-stop deceleration)
    double lagTimeConstant = 0.005;            ///< s
    double followingError = 0.002;             ///< m, default of 0x6065
    double positionMin = 0, positionMax = 0.1; ///< m, defaults of 0x607D
    double initialPosition = 0;                ///< m
};

class SimCspDrive final : public SimDrive {
public:
    SimCspDrive(std::string name, std::uint8_t id, const CspDriveParams& params);
    void step(double dt) override;

    double position() const { return x_; } ///< m, true position
    double velocity() const { return v_; } ///< m/s
    double reference() const { return reference_; }
    /// Moves the device (tests, initial pose); velocity cleared.
    void setPosition(double x)
    {
        x_ = x;
        v_ = 0;
    }
    const CspDriveParams& params() const { return params_; }

protected:
    std::int32_t positionCounts() const override;
    void applyTarget(std::int32_t target) override;

private:
    void moveTowards(double reference, double h);
    void brake(double h);

    CspDriveParams params_;
    double x_ = 0, v_ = 0;
    double reference_ = 0;
    double referenceVelocity_ = 0; ///< m/s, of the interpolated reference
    double from_ = 0;              ///< m, reference when the last target arrived
    double sinceTarget_ = 0;       ///< s since the last target
    double cycle_ = 1e-3;          ///< s, interpolation period (0x1006)
    bool haveTarget_ = false;
    std::int32_t targetCounts_ = 0;
};

struct CstDriveParams {
    double countsPerUnit = 1;               ///< counts per rad (joints) or per m (handle)
    double ratedTorque = 1;                 ///< N m
    double pinionRadius = 0;                ///< m; > 0: the handle (torque -> force on the rack)
    int channel = 0;                        ///< master chain 0..3, or 4 for the handle
    std::uint16_t maxTorquePerMille = 3000; ///< default of 0x6072
};

class SimCstDrive final : public SimDrive {
public:
    SimCstDrive(std::string name, std::uint8_t id, const CstDriveParams& params, SimMaster& master);
    void step(double dt) override;
    double appliedTorque() const { return applied_; } ///< N m at the motor, after limits and state

protected:
    std::int32_t positionCounts() const override;
    void applyTarget(std::int32_t target) override;

private:
    CstDriveParams params_;
    SimMaster& master_;
    std::int16_t torquePerMille_ = 0;
    double applied_ = 0;
};

} // namespace ns::sim
