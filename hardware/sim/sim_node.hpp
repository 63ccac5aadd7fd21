#pragma once
// A simulated CANopen node (CiA 301 slave side): NMT state machine with boot-up, an SDO server
// over its object dictionary (expedited only; aborts for unknown objects, read-only writes,
// wrong lengths and out-of-range values), heartbeat production at 0x1017, consumption of the
// console's heartbeat at 0x1016:01, EMCY, and SYNC -> onSync() for the device's PDOs.
// Subclasses are the devices (drives, force sensor). Frames go out through the transport given
// to attach(); a node never blocks and never allocates after construction.
#include "hardware/can/transport.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/sim/object_dictionary.hpp"

#include <cstdint>
#include <string>

namespace ns::sim {

/// Fault hooks of one node (tests and fault injection).
struct SimNodeFaults {
    bool heartbeatSilent = false;     ///< stops producing heartbeats (the rest still works)
    bool sdoSilent = false;           ///< never answers SDO requests
    std::int32_t sdoIgnoreIndex = -1; ///< never answers SDO requests for this index
    bool powerOff = false;            ///< sends and answers nothing at all (not even boot-up)
    bool pdoSilent = false;           ///< sends no TPDO on SYNC
};

class SimNode {
public:
    SimNode(std::string name, std::uint8_t id, std::uint32_t deviceType);
    virtual ~SimNode() = default;
    SimNode(const SimNode&) = delete;
    SimNode& operator=(const SimNode&) = delete;

    /// Where this node's frames go (the bus it is on); fd: send PDOs as CAN FD with bit-rate switch.
    void attach(can::CanTransport* out, bool fd)
    {
        out_ = out;
        fd_ = fd;
    }
    void setSyncCobId(std::uint16_t id) { syncCobId_ = id; }
    /// Power-on: sends the boot-up message and enters pre-operational.
    void powerOn(std::int64_t nowNs);

    /// A frame seen on the bus at nowNs (NMT, SYNC, SDO requests, RPDOs, heartbeats).
    void handleFrame(const can::CanFrame& f, std::int64_t nowNs);
    /// Timers: heartbeat production and supervision of the console's heartbeat.
    void poll(std::int64_t nowNs);
    /// Device physics over dt seconds.
    virtual void step(double dt) { (void)dt; }

    const std::string& name() const { return name_; }
    std::uint8_t id() const { return id_; }
    canopen::NmtWireState nmtState() const { return nmt_; }
    ObjectDictionary& od() { return od_; }
    const ObjectDictionary& od() const { return od_; }
    SimNodeFaults& faults() { return faults_; }
    bool consoleHeartbeatLost() const { return consoleLost_; }
    std::uint64_t sdoRequests() const { return sdoRequests_; }
    std::uint64_t sdoAbortsSent() const { return sdoAborts_; }
    std::uint64_t emcySent() const { return emcySent_; }
    std::uint64_t heartbeatsSent() const { return heartbeatsSent_; }
    std::uint64_t syncsSeen() const { return syncs_; }
    std::uint16_t lastEmcyCode() const { return lastEmcy_; }

protected:
    /// SYNC while operational: apply the received RPDO, send the TPDO.
    virtual void onSync(std::int64_t nowNs) = 0;
    /// An RPDO (0x200 + id) while operational.
    virtual void onRpdo(const can::CanFrame& f) { (void)f; }
    /// Reset node: application objects and the device back to power-on.
    virtual void onResetApplication() {}
    /// The NMT state left Operational.
    virtual void onLeftOperational() {}
    /// The console's heartbeat timed out (0x1016 consumer).
    virtual void onConsoleHeartbeatLost(std::int64_t nowNs) { (void)nowNs; }
    /// A write the dictionary accepted may still be refused by the device: return an abort code or 0.
    virtual std::uint32_t vetoWrite(std::uint16_t index, std::uint8_t sub, std::uint32_t value)
    {
        (void)index;
        (void)sub;
        (void)value;
        return 0;
    }
    /// After a successful SDO write.
    virtual void onWritten(std::uint16_t index, std::uint8_t sub) { (void)index, (void)sub; }

    bool send(can::CanFrame f);
    /// Sends a TPDO frame (as FD when the bus is FD).
    bool sendPdo(can::CanFrame f);
    void sendEmcy(std::uint16_t code, std::uint8_t errorRegister);
    bool operational() const { return nmt_ == canopen::NmtWireState::Operational; }

    ObjectDictionary od_;

private:
    void handleSdo(const can::CanFrame& f);
    void bootUp(std::int64_t nowNs);

    std::string name_;
    std::uint8_t id_;
    can::CanTransport* out_ = nullptr;
    bool fd_ = false;
    std::uint16_t syncCobId_ = canopen::kSyncCobId;
    canopen::NmtWireState nmt_ = canopen::NmtWireState::PreOperational;
    SimNodeFaults faults_;
    std::int64_t nextHeartbeatNs_ = 0;
    std::uint16_t heartbeatPeriodMs_ = 0;
    std::int64_t consoleLastNs_ = 0;
    bool consoleSeen_ = false;
    bool consoleLost_ = false;
    std::uint16_t lastEmcy_ = 0;
    std::uint64_t sdoRequests_ = 0, sdoAborts_ = 0, emcySent_ = 0, heartbeatsSent_ = 0, syncs_ = 0;
};

} // namespace ns::sim
