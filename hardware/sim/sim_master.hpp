#pragma once
// The simulated master device and the virtual operator holding it.
//
// The device is the spherical parallel master (orientation mu, x-y-z Euler angles) with the
// insertion handle (position x along its stroke). The operator's hand is a spring-damper pulling
// the device towards the operator's target (setTargetPose: from the GUI, a script or a recorded
// trajectory); the motors' torques act on the device against it, so force reflection is felt:
//   handle:      m x''   = k_hand (x_target - x) - (b_hand + b_dev) x' + F_motor
//   orientation: I mu''  = K_hand (mu_target - mu) - (B_hand + B_dev) mu' + E(mu)^T J^T tau_joint
// (J: the master Jacobian, phi' = J omega; E: Euler rates -> angular velocity). The encoders read
// the joint angles of master IK of the device pose (encoder frame: offsets and directions of
// the geometry undone), with fault hooks per chain (stuck, jump by an angle).
#include "core/kinematics/master_geometry.hpp"
#include "core/kinematics/master_kinematics.hpp"
#include "core/rt/snapshot_buffer.hpp"

#include <array>
#include <cstdint>
#include <mutex>

namespace ns::sim {

struct HandModel {
    double stiffness = 300;    ///< N/m, handle
    double damping = 4;        ///< N s/m, handle
    double rotStiffness = 2.0; ///< N m/rad, orientation
    double rotDamping = 0.08;  ///< N m s/rad, orientation
    bool holding = true;       ///< false: hand off the device (no spring, no damping)
};

/// What the virtual operator wants: a target pose and a hand.
struct OperatorState {
    std::array<double, 3> mu{}; ///< target orientation, rad (x-y-z Euler)
    double handle = 0;          ///< target handle position, m
    HandModel hand{};
};

/// The operator: a target pose and a hand. Set from any thread (the simulator dock in the GUI
/// thread, a scenario script, a test); read by the simulated master inside the control loop's
/// cycle, which takes no lock the GUI holds (ARCHITECTURE.md): the state is a seqlock that the
/// reader only tries, keeping its previous state when a write overlaps. The writers are serialised
/// among themselves by a mutex that the reader never takes.
class VirtualOperator {
public:
    using State = OperatorState;

    /// Where the operator wants the device: orientation (rad, x-y-z Euler) and handle position (m).
    void setTargetPose(const Vec3& mu, double handlePosition);
    void setHand(const HandModel& hand);
    void release(); ///< hand off the device
    void grasp();   ///< hand back on it

    /// The reader's side (one thread, never blocks): true and `out` set to the latest state, or
    /// false with `out` unchanged when a write overlapped this read.
    bool tryRead(State& out) const { return state_.tryRead(out); }
    /// Any thread but the loop's: the latest state (retries while a write overlaps).
    State read() const { return state_.read(); }

private:
    template <typename Change> void change(Change&& f)
    {
        std::lock_guard l(writers_);
        State s = state_.read(); // no write overlaps: the writers are serialised
        f(s);
        state_.write(s);
    }

    std::mutex writers_;
    SnapshotBuffer<State> state_;
};

struct SimMasterParams {
    double rotInertia = 2e-3;    ///< kg m^2 (about each Euler coordinate)
    double rotDamping = 0.01;    ///< N m s/rad, device friction
    double handleMass = 0.15;    ///< kg
    double handleDamping = 0.5;  ///< N s/m, device friction
    double handleStroke = 0.130; ///< m
    std::array<double, 4> countsPerRad{131072 / (2 * kPi), 131072 / (2 * kPi), 131072 / (2 * kPi), 131072 / (2 * kPi)};
    double handleCountsPerM = 200e3;
};

class SimMaster {
public:
    static constexpr int kHandleChannel = 4;

    SimMaster(const MasterGeometry& geometry, const SimMasterParams& params);

    VirtualOperator& op() { return operator_; }
    /// Motor torque of chain m (0..3), N m in the encoder's frame (the drive's own sign).
    void setMotorTorque(int chain, double torque) { motorTorque_[static_cast<std::size_t>(chain)] = torque; }
    /// Rack force of the handle motor, N, positive towards increasing handle position.
    void setHandleForce(double force) { handleForce_ = force; }
    void step(double dt);

    Vec3 mu() const { return mu_; }
    Vec3 muRate() const { return muDot_; }
    double handle() const { return x_; }
    double handleVelocity() const { return xDot_; }
    /// Places the device (tests, start-up), at rest.
    void setPose(const Vec3& mu, double handle);
    /// True joint angles phi1 (core convention) of the present pose.
    Vec4 jointAngles() const { return phi_; }
    /// Encoder position of a channel (0..3 chains, 4 handle), counts, with faults applied.
    std::int32_t encoderCounts(int channel) const;
    bool ikOk() const { return ikOk_; }

    // Encoder fault hooks, per chain (0..3).
    void setEncoderStuck(int chain, bool stuck);
    void setEncoderJump(int chain, double angle); ///< rad added to the reading (0 = none)
    void clearEncoderFaults();

private:
    void updateEncoders();

    MasterGeometry geometry_;
    MasterConstants constants_; ///< of geometry_: the substeps evaluate no sine of a constant
    SimMasterParams params_;
    VirtualOperator operator_;
    VirtualOperator::State op_{}; ///< the operator as last read (kept when a read overlaps a write)
    Vec3 mu_ = Vec3::Zero(), muDot_ = Vec3::Zero();
    double x_ = 0, xDot_ = 0;
    std::array<double, 4> motorTorque_{};
    double handleForce_ = 0;
    Vec4 phi_ = Vec4::Zero();
    bool ikOk_ = false;
    std::array<std::int32_t, 4> counts_{};
    std::array<bool, 4> stuck_{};
    std::array<std::int32_t, 4> stuckCounts_{};
    std::array<double, 4> jump_{};
};

} // namespace ns::sim
