#include "hardware/can/transport.hpp"

namespace ns::can {

const char* toString(BusState s)
{
    switch (s) {
    case BusState::ErrorActive: return "error-active";
    case BusState::ErrorWarning: return "error-warning";
    case BusState::ErrorPassive: return "error-passive";
    case BusState::BusOff: return "bus-off";
    }
    return "unknown";
}

bool passesFilters(const CanFrame& frame, std::span<const CanFilter> filters)
{
    if (filters.empty()) return true;
    for (const auto& f : filters) {
        const bool match = (frame.id & f.mask) == (f.id & f.mask);
        if (match != f.invert) return true;
    }
    return false;
}

} // namespace ns::can
