#include "core/control/master_haptics.hpp"

#include <cmath>

namespace ns {

const char* toString(HapticsMode m)
{
    switch (m) {
    case HapticsMode::Free: return "free";
    case HapticsMode::Hold: return "hold";
    case HapticsMode::Wall: return "wall";
    }
    return "unknown";
}

MasterHaptics::MasterHaptics(const MasterHapticsConfig& config, const MasterGeometry& geometry, double period)
    : config_(config), constants_(MasterConstants::from(geometry)), period_(period)
{
    alpha_ = config_.velocityCutoffHz > 0 ? 1.0 - std::exp(-2.0 * kPi * config_.velocityCutoffHz * period_) : 1.0;
}

MasterHapticsOutput MasterHaptics::update(const MasterHapticsInput& in)
{
    MasterHapticsOutput out;
    if (!in.phi.allFinite()) return out; // no torque on garbage (the supervisor faults on it)

    // Joint and platform velocities, differentiated and filtered.
    if (havePrevious_) {
        Vec4 d;
        for (int i = 0; i < 4; ++i)
            d[i] = wrapAngle(in.phi[i] - lastPhi_[i]) / period_;
        phiDot_ += alpha_ * (d - phiDot_);
        if (in.fkValid && in.mu.allFinite()) {
            const Vec3 muDot = (in.mu - lastMu_) / period_;
            omega_ += alpha_ * (eulerXyzRateMatrix(in.mu) * muDot - omega_);
        }
    }
    lastPhi_ = in.phi;
    if (in.fkValid && in.mu.allFinite()) lastMu_ = in.mu;
    havePrevious_ = true;

    Vec4 tau = Vec4::Zero();
    switch (in.mode) {
    case HapticsMode::Free: haveHold_ = false; break;
    case HapticsMode::Hold:
        if (!haveHold_) captureHold(in.phi);
        for (int i = 0; i < 4; ++i)
            tau[i] = config_.holdStiffness * wrapAngle(hold_[i] - in.phi[i]) - config_.holdDamping * phiDot_[i];
        break;
    case HapticsMode::Wall: {
        haveHold_ = false;
        Vec3 platform = Vec3::Zero();
        if (in.tiltExcess > 0 && in.tiltRestoreAxis.squaredNorm() > 0.5) {
            const Vec3 n = in.tiltRestoreAxis.normalized();
            const double pen = in.orientationScale * in.tiltExcess;
            platform += (config_.wallStiffness * pen - config_.wallDamping * omega_.dot(n)) * n;
            out.wallActive = true;
        }
        if (in.rollExcess != 0 && in.rollAxis.squaredNorm() > 0.5) {
            const Vec3 a = in.rollAxis.normalized();
            const double pen = in.orientationScale * in.rollExcess; // signed: beyond +limit > 0
            platform += (-config_.wallStiffness * pen - config_.wallDamping * omega_.dot(a)) * a;
            out.wallActive = true;
        }
        if (out.wallActive && in.fkValid) {
            Mat43 j;
            out.jacobianOk = masterJacobian(constants_, in.mu, in.phi, j);
            if (out.jacobianOk) {
                tau = distributePlatformTorque(j, platform);
                out.platformTorque = platform;
            }
        }
        break;
    }
    }
    if (!tau.allFinite()) tau.setZero();
    const double peak = tau.cwiseAbs().maxCoeff();
    if (peak > config_.maxJointTorque) {
        tau *= config_.maxJointTorque / peak;
        out.saturated = true;
    }
    out.torque = tau;
    return out;
}

} // namespace ns
