#include "hardware/sim/sim_drive.hpp"
#include "hardware/sim/sim_master.hpp"

#include <algorithm>

namespace ns::sim {

using namespace ns::canopen;

SimCstDrive::SimCstDrive(std::string name, std::uint8_t id, const CstDriveParams& p, SimMaster& master)
    : SimDrive(std::move(name), id, kModeCst), params_(p), master_(master)
{
    od_.add(od::kTargetTorque, 0, 2, OdAccess::ReadWrite, 0, true);
    od_.add(0x6072, 0, 2, OdAccess::ReadWrite, p.maxTorquePerMille); // max torque, per mille
    if (p.channel == SimMaster::kHandleChannel) {
        od_.add(od::kSoftwarePositionLimit, 0, 1, OdAccess::ReadOnly, 2);
        od_.add(od::kSoftwarePositionLimit, 1, 4, OdAccess::ReadWrite, 0, true);
        od_.add(od::kSoftwarePositionLimit, 2, 4, OdAccess::ReadWrite, 0x7FFFFFFF, true);
    }
}

std::int32_t SimCstDrive::positionCounts() const
{
    return master_.encoderCounts(params_.channel);
}

void SimCstDrive::applyTarget(std::int32_t target)
{
    torquePerMille_ = static_cast<std::int16_t>(target);
    od_.set(od::kTargetTorque, 0, static_cast<std::uint16_t>(torquePerMille_));
}

void SimCstDrive::step(double dt)
{
    (void)dt;
    double torque = 0;
    if (device_.operationEnabled()) {
        const double limit = od_.get(0x6072);
        const double pm = std::clamp(static_cast<double>(torquePerMille_), -limit, limit);
        torque = pm * 1e-3 * params_.ratedTorque;
    }
    // Quick stop and fault reaction of a torque drive: torque off at once.
    if (device_.state() == Cia402State::FaultReactionActive) faultReactionDone();
    if (device_.state() == Cia402State::QuickStopActive) quickStopDone();
    applied_ = torque;
    if (params_.channel == SimMaster::kHandleChannel) {
        master_.setHandleForce(params_.pinionRadius > 0 ? torque / params_.pinionRadius : 0.0);
    } else {
        master_.setMotorTorque(params_.channel, torque);
    }
}

} // namespace ns::sim
