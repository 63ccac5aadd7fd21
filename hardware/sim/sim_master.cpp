#include "hardware/sim/sim_master.hpp"

#include <cmath>

namespace ns::sim {

void VirtualOperator::setTargetPose(const Vec3& mu, double handlePosition)
{
    change([&](State& s) {
        s.mu = {mu[0], mu[1], mu[2]};
        s.handle = handlePosition;
    });
}

void VirtualOperator::setHand(const HandModel& hand)
{
    change([&](State& s) { s.hand = hand; });
}

void VirtualOperator::release()
{
    change([](State& s) { s.hand.holding = false; });
}

void VirtualOperator::grasp()
{
    change([](State& s) { s.hand.holding = true; });
}

SimMaster::SimMaster(const MasterGeometry& geometry, const SimMasterParams& params)
    : geometry_(geometry), constants_(MasterConstants::from(geometry)), params_(params)
{
    updateEncoders();
}

void SimMaster::setPose(const Vec3& mu, double handle)
{
    mu_ = mu;
    muDot_.setZero();
    x_ = std::clamp(handle, 0.0, params_.handleStroke);
    xDot_ = 0;
    updateEncoders();
}

void SimMaster::step(double dt)
{
    if (!(dt > 0)) return;
    operator_.tryRead(op_); // on an overlapping write, the operator of the last step once more
    const Vec3 targetMu(op_.mu[0], op_.mu[1], op_.mu[2]);
    const double targetX = op_.handle;
    const HandModel& hand = op_.hand;
    const double kr = hand.holding ? hand.rotStiffness : 0.0;
    const double br = (hand.holding ? hand.rotDamping : 0.0) + params_.rotDamping;
    const double kx = hand.holding ? hand.stiffness : 0.0;
    const double bx = (hand.holding ? hand.damping : 0.0) + params_.handleDamping;

    // Substeps keep the semi-implicit integration well inside its stability region.
    const int n = std::max(1, static_cast<int>(std::ceil(dt / 2.5e-4)));
    const double h = dt / n;
    for (int k = 0; k < n; ++k) {
        // Joint torques -> platform torque (base frame) -> generalised forces on the Euler angles.
        Vec3 q = Vec3::Zero();
        Mat43 j;
        if (ikOk_ && masterJacobian(constants_, mu_, phi_, j)) {
            Vec4 tauJoint;
            for (int m = 0; m < 4; ++m)
                tauJoint[m] = geometry_.chains[static_cast<std::size_t>(m)].encoderDirection *
                              motorTorque_[static_cast<std::size_t>(m)];
            q = eulerXyzRateMatrix(mu_).transpose() * (j.transpose() * tauJoint);
        }
        const Vec3 acc = (kr * (targetMu - mu_) - br * muDot_ + q) / params_.rotInertia;
        muDot_ += h * acc;
        mu_ += h * muDot_;

        const double ax = (kx * (targetX - x_) - bx * xDot_ + handleForce_) / params_.handleMass;
        xDot_ += h * ax;
        x_ += h * xDot_;
        if (x_ < 0) {
            x_ = 0;
            xDot_ = std::max(0.0, xDot_);
        } else if (x_ > params_.handleStroke) {
            x_ = params_.handleStroke;
            xDot_ = std::min(0.0, xDot_);
        }
        updateEncoders();
    }
}

void SimMaster::updateEncoders()
{
    const MasterInverseResult ik = solveMasterInverse(constants_, mu_);
    ikOk_ = ik.status == MasterIkStatus::Ok;
    if (!ikOk_) return; // outside the reachable set the encoders keep their last reading
    phi_ = ik.phi;
    for (int m = 0; m < 4; ++m) {
        const double enc = wrapAngle(geometry_.encoderFromJoint(m, phi_[m]));
        counts_[static_cast<std::size_t>(m)] =
            static_cast<std::int32_t>(std::lround(enc * params_.countsPerRad[static_cast<std::size_t>(m)]));
    }
}

std::int32_t SimMaster::encoderCounts(int channel) const
{
    if (channel == kHandleChannel) return static_cast<std::int32_t>(std::lround(x_ * params_.handleCountsPerM));
    const auto c = static_cast<std::size_t>(channel);
    if (stuck_[c]) return stuckCounts_[c];
    // The 32-bit position wraps as a real encoder's does (in unsigned arithmetic: no overflow).
    const auto jump = static_cast<std::int64_t>(std::llround(jump_[c] * params_.countsPerRad[c]));
    return static_cast<std::int32_t>(static_cast<std::uint32_t>(counts_[c]) + static_cast<std::uint32_t>(jump));
}

void SimMaster::setEncoderStuck(int chain, bool stuck)
{
    const auto c = static_cast<std::size_t>(chain);
    if (stuck && !stuck_[c]) stuckCounts_[c] = encoderCounts(chain);
    stuck_[c] = stuck;
}

void SimMaster::setEncoderJump(int chain, double angle)
{
    jump_[static_cast<std::size_t>(chain)] = angle;
}

void SimMaster::clearEncoderFaults()
{
    stuck_.fill(false);
    jump_.fill(0.0);
}

} // namespace ns::sim
