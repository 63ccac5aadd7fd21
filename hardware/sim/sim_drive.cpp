#include "hardware/sim/sim_drive.hpp"

#include "hardware/canopen/sdo_client.hpp"

#include <algorithm>
#include <cmath>

namespace ns::sim {

using namespace ns::canopen;

namespace {
constexpr double kSubstep = 2.5e-4; // s
constexpr std::uint16_t kOptionFault = 1, kOptionDisable = 2, kOptionQuickStop = 3;

std::int32_t clampCounts(double c)
{
    return static_cast<std::int32_t>(std::clamp(std::round(c), -2147483648.0, 2147483647.0));
}
} // namespace

SimDrive::SimDrive(std::string name, std::uint8_t id, std::int8_t supportedMode)
    : SimNode(std::move(name), id, 0x00020192), supportedMode_(supportedMode)
{
    od_.add(od::kAbortConnection, 0, 2, OdAccess::ReadWrite, kOptionFault, true);
    od_.setRange(od::kAbortConnection, 0, 0, 3);
    od_.add(0x603F, 0, 2, OdAccess::ReadOnly, 0);                      // error code
    od_.add(od::kQuickStopOption, 0, 2, OdAccess::ReadWrite, 6, true); // quick stop option code
    od_.setRange(od::kQuickStopOption, 0, 0, 8);
    od_.add(od::kControlword, 0, 2, OdAccess::ReadWrite, 0);
    od_.add(od::kStatusword, 0, 2, OdAccess::ReadOnly, 0);
    od_.add(od::kModesOfOperation, 0, 1, OdAccess::ReadWrite, 0, true);
    od_.add(0x6061, 0, 1, OdAccess::ReadOnly, 0, true); // modes of operation display
    od_.add(od::kPositionActual, 0, 4, OdAccess::ReadOnly, 0, true);
}

void SimDrive::onRpdo(const can::CanFrame& f)
{
    if (supportedMode_ == kModeCsp) {
        CspCommand c;
        if (!decodeCspRpdo(f, c)) return;
        pendingControlword_ = c.controlword;
        pendingTarget_ = c.targetPosition;
    } else {
        CstCommand c;
        if (!decodeCstRpdo(f, c)) return;
        pendingControlword_ = c.controlword;
        pendingTarget_ = c.targetTorquePerMille;
    }
    pending_ = true;
}

void SimDrive::onSync(std::int64_t nowNs)
{
    (void)nowNs;
    if (pending_) {
        // Synchronous RPDO: what arrived since the last SYNC takes effect now.
        pending_ = false;
        const bool wasFault = device_.state() == Cia402State::Fault;
        std::uint16_t cw = pendingControlword_;
        // Without its mode of operation set the drive refuses to enable (stays switched on).
        if (mode() != supportedMode_ && device_.state() == Cia402State::SwitchedOn && (cw & 0x008F) == 0x000F) {
            cw = cw::kSwitchOn;
        }
        device_.applyControlword(cw);
        if (wasFault && device_.state() != Cia402State::Fault) {
            od_.set(0x603F, 0, 0);
            sendEmcy(0x0000, 0x00); // error reset
        }
        lastControlword_ = pendingControlword_;
        lastTarget_ = pendingTarget_;
        od_.set(od::kControlword, 0, pendingControlword_);
        applyTarget(pendingTarget_);
        ++rpdosApplied_;
    }
    const std::int32_t pos = positionCounts();
    od_.set(od::kPositionActual, 0, static_cast<std::uint32_t>(pos));
    od_.set(od::kStatusword, 0, device_.statusword());
    sendPdo(encodeDriveTpdo(id(), {device_.statusword(), pos}));
}

void SimDrive::onResetApplication()
{
    device_.reset();
    pending_ = false;
    lastControlword_ = 0;
}

void SimDrive::onLeftOperational()
{
    // Losing the PDO channel while moving is a communication fault: stop safely.
    if (device_.externalQuickStop()) sendEmcy(0x8140, 0x11); // recovered from bus-off / NMT left operational
}

void SimDrive::onConsoleHeartbeatLost(std::int64_t nowNs)
{
    (void)nowNs;
    switch (od_.get(od::kAbortConnection)) {
    case kOptionFault:
        if (device_.operationEnabled()) fault(0x8130, 0x11);
        break;
    case kOptionDisable: device_.externalDisable(); break;
    case kOptionQuickStop: device_.externalQuickStop(); break;
    default: break;
    }
}

std::uint32_t SimDrive::vetoWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t value)
{
    (void)sub;
    if (index == od::kModesOfOperation) {
        if (device_.operationEnabled()) return kSdoAbortDeviceState;
        const auto m = static_cast<std::int8_t>(value & 0xFF);
        if (m != supportedMode_) return kSdoAbortInvalidValue;
    }
    return 0;
}

void SimDrive::onWritten(std::uint16_t index, std::uint8_t sub)
{
    (void)sub;
    if (index == od::kModesOfOperation) od_.set(0x6061, 0, od_.get(od::kModesOfOperation));
}

void SimDrive::fault(std::uint16_t emcyCode, std::uint8_t errorRegister)
{
    const auto s = device_.state();
    if (s == Cia402State::Fault || s == Cia402State::FaultReactionActive) return;
    device_.raiseFault();
    od_.set(0x603F, 0, emcyCode);
    sendEmcy(emcyCode, errorRegister);
}

void SimDrive::injectFault(std::uint16_t emcyCode)
{
    fault(emcyCode, 0x03); // generic + current
}

void SimDrive::faultReactionDone()
{
    device_.completeFaultReaction();
}

void SimDrive::quickStopDone()
{
    const auto option = od_.getSigned(od::kQuickStopOption);
    if (option < 5) device_.completeQuickStop();
}

// --- CSP ------------------------------------------------------------------------------------

SimCspDrive::SimCspDrive(std::string name, std::uint8_t id, const CspDriveParams& p)
    : SimDrive(std::move(name), id, kModeCsp), params_(p), x_(p.initialPosition), reference_(p.initialPosition)
{
    od_.add(od::kTargetPosition, 0, 4, OdAccess::ReadWrite, 0, true);
    od_.add(od::kSoftwarePositionLimit, 0, 1, OdAccess::ReadOnly, 2);
    od_.add(od::kSoftwarePositionLimit, 1, 4, OdAccess::ReadWrite,
            static_cast<std::uint32_t>(clampCounts(p.positionMin * p.countsPerUnit)), true);
    od_.add(od::kSoftwarePositionLimit, 2, 4, OdAccess::ReadWrite,
            static_cast<std::uint32_t>(clampCounts(p.positionMax * p.countsPerUnit)), true);
    od_.add(od::kFollowingErrorWindow, 0, 4, OdAccess::ReadWrite,
            static_cast<std::uint32_t>(clampCounts(p.followingError * p.countsPerUnit)));
    od_.add(od::kMaxProfileVelocity, 0, 4, OdAccess::ReadWrite,
            static_cast<std::uint32_t>(clampCounts(p.maxVelocity * p.countsPerUnit)));
    targetCounts_ = clampCounts(x_ * p.countsPerUnit);
}

std::int32_t SimCspDrive::positionCounts() const
{
    return clampCounts(x_ * params_.countsPerUnit);
}

void SimCspDrive::applyTarget(std::int32_t target)
{
    // As CSP drives do, the new target is reached by linear interpolation over one
    // communication cycle (0x1006) from where the reference is now.
    cycle_ = od_.get(od::kCommCyclePeriod) > 0 ? od_.get(od::kCommCyclePeriod) * 1e-6 : 1e-3;
    from_ = haveTarget_ ? reference_ : x_;
    haveTarget_ = true;
    sinceTarget_ = 0;
    targetCounts_ = target;
    od_.set(od::kTargetPosition, 0, static_cast<std::uint32_t>(target));
}

void SimCspDrive::brake(double h)
{
    const double dv = params_.maxAcceleration * h;
    v_ = std::abs(v_) <= dv ? 0.0 : v_ - std::copysign(dv, v_);
    x_ += v_ * h;
}

void SimCspDrive::moveTowards(double ref, double h)
{
    const double e = ref - x_;
    const double a = params_.maxAcceleration;
    // First-order lag (v = e / tau), with the speed towards the reference capped (relative to the
    // reference's own motion) so that the drive can still stop at it with its acceleration limit (looking one
    // substep ahead, so that the discrete ramp does not overshoot a reference that stops), then
    // the velocity and acceleration limits. A drive without lag (tau 0) reaches the reference
    // within one substep.
    const double lag = params_.lagTimeConstant > 0 ? params_.lagTimeConstant : h;
    const double ahead = std::max(0.0, std::abs(e) - std::abs(v_ - referenceVelocity_) * h);
    const double cap = std::sqrt(2.0 * a * ahead);
    double vWanted = e >= 0 ? std::min(e / lag, referenceVelocity_ + cap) : std::max(e / lag, referenceVelocity_ - cap);
    vWanted = std::clamp(vWanted, -params_.maxVelocity, params_.maxVelocity);
    v_ += std::clamp(vWanted - v_, -a * h, a * h);
    const double next = x_ + v_ * h;
    if (referenceVelocity_ == 0.0 && (ref - next) * e < 0) { // would pass a still reference: arrive, stop
        x_ = ref;
        v_ = 0;
        return;
    }
    x_ = next;
}

void SimCspDrive::step(double dt)
{
    if (!(dt > 0)) return;
    const int n = std::max(1, static_cast<int>(std::ceil(dt / kSubstep)));
    const double h = dt / n;
    const double lo = od_.getSigned(od::kSoftwarePositionLimit, 1) / params_.countsPerUnit;
    const double hi = od_.getSigned(od::kSoftwarePositionLimit, 2) / params_.countsPerUnit;
    const double window = od_.get(od::kFollowingErrorWindow) / params_.countsPerUnit;
    if (device_.takeEnteredOperation()) {
        v_ = 0;
        reference_ = from_ = x_;
        sinceTarget_ = cycle_;
    }
    const double lower = std::min(lo, hi), upper = std::max(lo, hi);
    for (int k = 0; k < n; ++k) {
        switch (device_.state()) {
        case Cia402State::OperationEnabled: {
            const double target = std::clamp(targetCounts_ / params_.countsPerUnit, lower, upper);
            sinceTarget_ += h;
            const double w = std::min(1.0, sinceTarget_ / cycle_);
            reference_ = from_ + w * (target - from_);
            referenceVelocity_ = w < 1.0 ? (target - from_) / cycle_ : 0.0;
            moveTowards(reference_, h);
            break;
        }
        case Cia402State::QuickStopActive:
        case Cia402State::FaultReactionActive: brake(h); break;
        default:
            v_ = 0; // brake engaged
            reference_ = x_;
            break;
        }
    }
    if (device_.state() == Cia402State::OperationEnabled) {
        const bool following =
            window > 0 && od_.get(od::kFollowingErrorWindow) != 0xFFFFFFFFu && std::abs(reference_ - x_) > window;
        if (following) {
            device_.setFollowingError(true);
            fault(0x8611, 0x21); // following error; error register: generic + device profile
        }
    }
    if (device_.state() == Cia402State::FaultReactionActive && v_ == 0.0) faultReactionDone();
    if (device_.state() == Cia402State::QuickStopActive && v_ == 0.0) quickStopDone();
    device_.setTargetReached(std::abs(reference_ - x_) < 1.0 / params_.countsPerUnit && std::abs(v_) < 1e-6);
}

} // namespace ns::sim
