#pragma once
// Bus load is physics: the time each bus is busy per control cycle, from the configured nodes,
// frame sizes and bit rates, and the check that refuses a configuration above 80 %.
//
// Frame lengths are worst cases (every stuffable bit stuffed), including the 3-bit intermission:
// - Classic CAN (Davis, Burns, Bril, Lukkien 2007), n payload bytes:
//     11-bit id: 47 + 8n + floor((34 + 8n - 1) / 4) bits   (6 bytes: 115 bits, 115 us at 1 Mbit/s)
//     29-bit id: 67 + 8n + floor((54 + 8n - 1) / 4) bits
// - CAN FD (ISO 11898-1:2015), split into the arbitration phase (nominal bit rate) and the data
//   phase (data bit rate, when BRS is set):
//     nominal: SOF, identifier, RRS, IDE, FDF, res, BRS (17 bits base / 36 extended) plus their
//              worst-case dynamic stuff bits floor((bits - 1) / 4), and CRC delimiter, ACK slot,
//              ACK delimiter, EOF (7) and intermission (3): 13 bits;
//     data:    ESI, DLC (4), 8n payload bits, the remaining dynamic stuff bits (worst case over
//              SOF..end of data: floor((bits - 1) / 4), minus those counted in the arbitration
//              phase), stuff count (4), CRC (17 bits up to 16 bytes, 21 above) and its fixed stuff
//              bits (one before the stuff count and after every 4th bit: 6 with CRC-17, 7 with
//              CRC-21).
//   Approximations (all conservative): the BRS bit and the CRC delimiter are counted at the
//   nominal rate although the switch happens at their sample points; the dynamic stuff bits are
//   the worst case, split between the phases at the BRS bit.
//
// Traffic per cycle on each bus: one SYNC (0 bytes), one RPDO (6 bytes) per driven node, one
// TPDO (6 bytes) per node, plus heartbeats (1 byte) averaged per cycle: every node's at
// node_heartbeat_ms and the console's at console_heartbeat_ms (the console is on every bus).
// On a CAN FD bus the PDOs are FD frames with BRS; SYNC and heartbeats are counted as classic
// frames (CiA 301), which is the longer of the two. SDO, NMT and EMCY traffic is event-driven
// (start-up, faults) and not part of the cyclic load.
#include "hardware/can/can_config.hpp"
#include "hardware/can/can_frame.hpp"

#include <optional>
#include <string>
#include <vector>

namespace ns::can {

constexpr double kMaxBusLoad = 0.80; ///< refuse a configuration above 80 % load
constexpr unsigned kPdoBytes = 6;
constexpr unsigned kSyncBytes = 0;
constexpr unsigned kHeartbeatBytes = 1;

/// Worst-case length in bits of a classic data frame with n payload bytes (0..8).
unsigned classicFrameBits(unsigned payloadBytes, bool extended = false);

struct FdFrameBits {
    unsigned nominalBits = 0; ///< sent at the nominal (arbitration) bit rate
    unsigned dataBits = 0;    ///< sent at the data bit rate (nominal rate without BRS)
};
/// Worst-case CAN FD frame of n payload bytes (rounded up to a valid FD length).
FdFrameBits fdFrameBits(unsigned payloadBytes, bool extended = false);

/// Seconds on the wire.
double classicFrameTimeS(unsigned payloadBytes, double bitrateBps, bool extended = false);
double fdFrameTimeS(unsigned payloadBytes, double nominalBitrateBps, double dataBitrateBps, bool brs = true,
                    bool extended = false);

struct BusLoadItem {
    std::string what;      ///< "SYNC", "RPDO", "TPDO", "node heartbeats", "console heartbeat"
    double framesPerCycle; ///< heartbeats: average over cycles
    unsigned payloadBytes;
    bool fd;
    double frameTimeS;
    double timePerCycleS;
};

struct BusLoad {
    std::string bus;
    bool fd = false;
    double nominalBitrateBps = 0;
    double dataBitrateBps = 0;
    double periodS = 0;
    std::size_t nodes = 0;
    std::vector<BusLoadItem> items;
    double busyTimePerCycleS = 0;
    double load = 0; ///< busy fraction of the period (1.0 = 100 %)
    double limit = kMaxBusLoad;
    double minPeriodS = 0; ///< shortest period at which this bus stays within the limit (inf: never)
    bool withinLimit() const { return load <= limit; }
};

/// Load of one bus at `periodS` (the configured period when not given).
BusLoad computeBusLoad(const CanConfig& config, const CanBusConfig& bus, std::optional<double> periodS = {},
                       double limit = kMaxBusLoad);
/// All buses, in configuration order.
std::vector<BusLoad> computeBusLoads(const CanConfig& config, std::optional<double> periodS = {},
                                     double limit = kMaxBusLoad);

} // namespace ns::can
