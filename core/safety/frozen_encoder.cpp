#include "core/safety/frozen_encoder.hpp"

#include <cmath>

namespace ns {

void FrozenEncoderCheck::reset()
{
    primed_ = false;
    frozenCycles_.fill(0);
}

FrozenEncoderResult FrozenEncoderCheck::update(const std::array<double, 4>& raw, const Vec4& phi,
                                               const Vec4& phiFromPose)
{
    FrozenEncoderResult worst;
    for (std::size_t m = 0; m < 4; ++m) {
        const auto i = static_cast<Eigen::Index>(m);
        const double mismatch = std::remainder(phiFromPose[i] - phi[i], 2 * 3.14159265358979323846);
        if (!primed_ || raw[m] != last_[m]) {
            // The reading moved (or this is the first look): a new freeze may start here.
            last_[m] = raw[m];
            mismatchAtFreeze_[m] = mismatch;
            frozenCycles_[m] = 0;
            continue;
        }
        if (frozenCycles_[m] < kMinFrozenCycles) ++frozenCycles_[m];
        const double change = std::abs(mismatch - mismatchAtFreeze_[m]);
        if (frozenCycles_[m] >= kMinFrozenCycles && change > limit_ && change > worst.mismatchChange) {
            worst.chain = static_cast<int>(m);
            worst.mismatchChange = change;
        }
    }
    primed_ = true;
    return worst;
}

} // namespace ns
