#pragma once
// The pose measured from the rig state: master joint angles from the encoders, master FK (warm
// start, redundant-chain residual), slave FK of the measured legs (the last valid pose is held
// while the solver fails) and the needle tip. One function for the control cycle and the offline
// trace decoder (hardware/rig/trace_session), so both report the same numbers for the same
// state. Real-time safe: fixed-size values only, no allocation, no exceptions.
#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "core/rig/rig_types.hpp"
#include "core/session/session_types.hpp"

#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace ns {

/// What is carried from one measurement to the next: the solvers' warm starts and the last valid
/// slave pose.
struct PoseTracker {
    MasterFkState master{};
    MasterFkOptions masterOptions{};
    SlaveFkState slave{};
    SlavePose slavePose{};
};

/// Which parts of the rig state hold measurements. The control cycle measures everything; the
/// trace decoder only what the trace's buses carry (a part not measured reads NaN).
struct MeasuredParts {
    std::array<bool, 4> masterJoint{true, true, true, true};
    bool slaveLegs = true;
    bool needleDepth = true;
};

struct MeasuredPose {
    Vec4 phi = Vec4::Zero(); ///< master joint angles, rad (NaN where not measured)
    MasterForwardResult master{};
    SlavePose slave{}; ///< the last valid slave FK pose
    bool slaveMeasured = false;
    Vec3 tip = Vec3::Zero(); ///< needle tip, m, base frame
    bool tipMeasured = false;
};

/// Measures the pose of `state` with the models `master` / `slave`, updating the warm starts in
/// `tracker`.
inline MeasuredPose measurePose(const MasterGeometry& master, const SlaveGeometry& slave, const RigState& state,
                                PoseTracker& tracker, const MeasuredParts& parts = {})
{
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    MeasuredPose p;
    for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        p.phi[m] = parts.masterJoint[i] ? master.jointFromEncoder(m, state.masterJoint[i]) : kNaN;
    }
    p.master = solveMasterForward(master, p.phi, tracker.master, tracker.masterOptions);
    p.slaveMeasured = parts.slaveLegs;
    if (parts.slaveLegs) {
        const Vec4 legs(state.legLength[0], state.legLength[1], state.legLength[2], state.legLength[3]);
        const SlaveForwardResult sfk = solveSlaveForward(slave, legs, tracker.slave);
        if (sfk.status != SlaveStatus::NotConverged && sfk.status != SlaveStatus::InvalidInput)
            tracker.slavePose = sfk.pose;
    }
    p.slave = tracker.slavePose;
    p.tipMeasured = parts.slaveLegs && parts.needleDepth;
    if (p.tipMeasured) p.tip = needleTip(p.slave, state.needleDepth);
    return p;
}

/// The pose's fields of a ControlSample (master joints, FK result, slave pose, tip; NaN where
/// not measured).
inline void writePose(const MeasuredPose& p, ControlSample& s)
{
    constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
    for (int m = 0; m < 4; ++m)
        s.masterJoint[static_cast<std::size_t>(m)] = p.phi[m];
    for (int k = 0; k < 3; ++k) {
        const auto i = static_cast<std::size_t>(k);
        s.masterMu[i] = p.master.mu[k];
        s.slaveMu[i] = p.slaveMeasured ? p.slave.mu[k] : kNaN;
        s.tipPosition[i] = p.tipMeasured ? p.tip[k] : kNaN;
    }
    s.masterResidual = p.master.residual;
    s.fkIterations = static_cast<std::uint8_t>(std::clamp(p.master.iterations, 0, 255));
    s.fkStatus = static_cast<std::uint8_t>(p.master.status);
    s.slavePlateDistance = p.slaveMeasured ? p.slave.d : kNaN;
}

} // namespace ns
