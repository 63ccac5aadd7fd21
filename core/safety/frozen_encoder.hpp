#pragma once
// A stuck master encoder found without waiting for large motion. The redundant
// chain's residual (supervisor: EncoderInconsistency, node Count) needs the master to move until
// the four chains disagree by residual_limit_deg in RMS; a frozen encoder injected at rest went
// unseen through a whole target-tracking run. This check looks at each chain on its own:
//
//   the chain's reading stays bit-for-bit the same for kMinFrozenCycles or more, while the joint
//   angle that the measured pose requires of that chain (master IK of the FK pose, which the other
//   three chains carry) moves away from where it was when the reading froze by more than `limit`.
//
// A healthy encoder cannot do that: moving by `limit` (0.1 deg = 36 counts of a 131072-count
// encoder) changes its reading. A static mismatch (calibration, model error) does not trip it:
// only the change since the freeze counts. At rest nothing moves and nothing can be told; the
// first motion of the hand that turns the stuck joint by `limit` does (latency in the README).
// Real-time: fixed-size state, no allocation.
#include "core/kinematics/master_kinematics.hpp"

#include <array>
#include <cstdint>

namespace ns {

struct FrozenEncoderResult {
    int chain = -1;            ///< 0..3: the chain whose reading is frozen; -1: none
    double mismatchChange = 0; ///< rad, how far the pose moved that joint since the freeze
};

class FrozenEncoderCheck {
public:
    static constexpr std::uint32_t kMinFrozenCycles = 10;

    explicit FrozenEncoderCheck(double limit = 0.1 * 3.14159265358979323846 / 180) : limit_(limit) {}
    double limit() const { return limit_; }
    /// Forget every freeze (the pose was not usable: FK or IK failed).
    void reset();
    /// One cycle: `raw` as read (bit-for-bit compared), `phi` the joint angles in the kinematic
    /// convention, `phiFromPose` the master IK of the FK pose. The worst frozen chain beyond the limit.
    FrozenEncoderResult update(const std::array<double, 4>& raw, const Vec4& phi, const Vec4& phiFromPose);

private:
    double limit_;
    bool primed_ = false;
    std::array<double, 4> last_{};
    std::array<double, 4> mismatchAtFreeze_{};
    std::array<std::uint32_t, 4> frozenCycles_{};
};

} // namespace ns
