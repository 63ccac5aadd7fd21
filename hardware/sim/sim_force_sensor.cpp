#include "hardware/sim/sim_force_sensor.hpp"

#include <algorithm>
#include <cmath>

namespace ns::sim {

using namespace ns::canopen;

SimForceSensor::SimForceSensor(std::string name, std::uint8_t id, const ForceSensorParams& params)
    : SimNode(std::move(name), id, 0x00000194), params_(params), noise_(params.noiseRms, params.seed)
{
}

void SimForceSensor::onResetApplication()
{
    overloadReported_ = faultReported_ = false;
}

void SimForceSensor::onSync(std::int64_t nowNs)
{
    (void)nowNs;
    const double noisy = trueForce_ + params_.bias + noise_.next();
    const bool overload = forcedOverload_ || !(std::abs(noisy) <= params_.range);
    double reading = std::clamp(noisy, -params_.range, params_.range);
    if (forcedOverload_) reading = std::copysign(params_.range, noisy == 0 ? 1.0 : noisy);
    ForceSample s;
    s.forceMilliNewton = static_cast<std::int32_t>(std::lround(reading * 1e3));
    std::uint16_t status = 0;
    if (overload) status |= kForceOverloadBit;
    if (sensorFault_) {
        status |= kForceFaultBit;
        s.forceMilliNewton = kInvalidValue;
    }
    if (!counterFrozen_) ++counter_;
    status = static_cast<std::uint16_t>(status | (counter_ << 8));
    s.status = status;
    lastReading_ = reading;
    // Report the changes of the error conditions once.
    if (overload != overloadReported_) {
        overloadReported_ = overload;
        sendEmcy(overload ? 0xFF01 : 0x0000, overload ? 0x81 : 0x00);
    }
    if (sensorFault_ != faultReported_) {
        faultReported_ = sensorFault_;
        sendEmcy(sensorFault_ ? 0xFF02 : 0x0000, sensorFault_ ? 0x81 : 0x00);
    }
    if (sendPdo(encodeForceTpdo(id(), s))) ++samples_;
}

} // namespace ns::sim
