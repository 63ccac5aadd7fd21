#include "hardware/can/bus_load.hpp"

#include <algorithm>
#include <limits>

namespace ns::can {

unsigned classicFrameBits(unsigned n, bool extended)
{
    n = std::min(n, 8u);
    const unsigned fixed = extended ? 67 : 47;     // all bits but the payload, with the 3-bit intermission
    const unsigned stuffable = extended ? 54 : 34; // SOF .. CRC without the payload
    return fixed + 8 * n + (stuffable + 8 * n - 1) / 4;
}

FdFrameBits fdFrameBits(unsigned n, bool extended)
{
    n = fdPaddedLength(std::min(n, 64u));
    const unsigned arbitration = extended ? 36 : 17; // SOF .. BRS
    const unsigned control = 5;                      // ESI + DLC
    const unsigned dynamic = arbitration + control + 8 * n;
    const unsigned stuffTotal = (dynamic - 1) / 4;
    const unsigned stuffArbitration = (arbitration - 1) / 4;
    const unsigned crcBits = n <= 16 ? 17 : 21;
    const unsigned fixedStuff = n <= 16 ? 6 : 7;
    const unsigned trailer = 1 + 1 + 1 + 7 + 3; // CRC delimiter, ACK slot, ACK delimiter, EOF, intermission
    FdFrameBits b;
    b.nominalBits = arbitration + stuffArbitration + trailer;
    b.dataBits = control + 8 * n + (stuffTotal - stuffArbitration) + 4 + crcBits + fixedStuff;
    return b;
}

double classicFrameTimeS(unsigned n, double bitrateBps, bool extended)
{
    return static_cast<double>(classicFrameBits(n, extended)) / bitrateBps;
}

double fdFrameTimeS(unsigned n, double nominalBitrateBps, double dataBitrateBps, bool brs, bool extended)
{
    const FdFrameBits b = fdFrameBits(n, extended);
    return static_cast<double>(b.nominalBits) / nominalBitrateBps +
           static_cast<double>(b.dataBits) / (brs ? dataBitrateBps : nominalBitrateBps);
}

BusLoad computeBusLoad(const CanConfig& config, const CanBusConfig& bus, std::optional<double> periodS, double limit)
{
    BusLoad l;
    l.bus = bus.name;
    l.fd = bus.fd;
    l.nominalBitrateBps = bus.nominalBitrateBps;
    l.dataBitrateBps = bus.fd ? bus.dataBitrateBps : 0;
    l.periodS = periodS.value_or(config.periodS);
    l.limit = limit;
    const auto nodes = config.nodesOnBus(bus.name);
    l.nodes = nodes.size();
    std::size_t rpdos = 0, tpdos = 0;
    for (const auto* n : nodes) {
        rpdos += hasRpdo(n->kind) ? 1 : 0;
        tpdos += hasTpdo(n->kind) ? 1 : 0;
    }
    const double classicHb = classicFrameTimeS(kHeartbeatBytes, bus.nominalBitrateBps);
    const double pdo = bus.fd ? fdFrameTimeS(kPdoBytes, bus.nominalBitrateBps, bus.dataBitrateBps, true)
                              : classicFrameTimeS(kPdoBytes, bus.nominalBitrateBps);
    auto add = [&](std::string what, double frames, unsigned bytes, bool fd, double frameTime) {
        if (frames <= 0) return;
        l.items.push_back({std::move(what), frames, bytes, fd, frameTime, frames * frameTime});
    };
    add("SYNC", 1, kSyncBytes, false, classicFrameTimeS(kSyncBytes, bus.nominalBitrateBps));
    add("RPDO", static_cast<double>(rpdos), kPdoBytes, bus.fd, pdo);
    add("TPDO", static_cast<double>(tpdos), kPdoBytes, bus.fd, pdo);
    add("node heartbeats", static_cast<double>(nodes.size()) * l.periodS / config.nodeHeartbeatS, kHeartbeatBytes,
        false, classicHb);
    add("console heartbeat", l.periodS / config.consoleHeartbeatS, kHeartbeatBytes, false, classicHb);

    double cyclic = 0, heartbeatPerSecond = 0;
    for (const auto& item : l.items) {
        l.busyTimePerCycleS += item.timePerCycleS;
        if (item.what.find("heartbeat") != std::string::npos)
            heartbeatPerSecond += item.timePerCycleS / l.periodS;
        else
            cyclic += item.timePerCycleS;
    }
    l.load = l.busyTimePerCycleS / l.periodS;
    // load(T) = cyclic / T + heartbeat share, so the limit is met from T = cyclic / (limit - share).
    l.minPeriodS =
        heartbeatPerSecond < limit ? cyclic / (limit - heartbeatPerSecond) : std::numeric_limits<double>::infinity();
    return l;
}

std::vector<BusLoad> computeBusLoads(const CanConfig& config, std::optional<double> periodS, double limit)
{
    std::vector<BusLoad> out;
    for (const auto& bus : config.buses)
        out.push_back(computeBusLoad(config, bus, periodS, limit));
    return out;
}

} // namespace ns::can
