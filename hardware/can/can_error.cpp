#include "hardware/can/can_error.hpp"

#include <cstdio>
#include <linux/can.h>
#include <linux/can/error.h>

namespace ns::can {

static_assert(err::kTxTimeout == CAN_ERR_TX_TIMEOUT && err::kLostArbitration == CAN_ERR_LOSTARB &&
              err::kController == CAN_ERR_CRTL && err::kProtocol == CAN_ERR_PROT && err::kTransceiver == CAN_ERR_TRX &&
              err::kNoAck == CAN_ERR_ACK && err::kBusOff == CAN_ERR_BUSOFF && err::kBusError == CAN_ERR_BUSERROR &&
              err::kRestarted == CAN_ERR_RESTARTED && err::kCounters == CAN_ERR_CNT && err::kErrorFlag == CAN_ERR_FLAG);

CanErrorInfo decodeErrorFrame(const CanFrame& frame)
{
    CanErrorInfo e;
    if (!frame.error) return e;
    const std::uint32_t c = frame.id & CAN_ERR_MASK;
    const auto& d = frame.data;
    e.classes = c;
    e.txTimeout = c & CAN_ERR_TX_TIMEOUT;
    e.lostArbitration = c & CAN_ERR_LOSTARB;
    if (e.lostArbitration && d[0] != CAN_ERR_LOSTARB_UNSPEC) e.lostArbitrationBit = d[0];
    e.controllerProblem = c & CAN_ERR_CRTL;
    if (e.controllerProblem) {
        auto& p = e.controller;
        p.raw = d[1];
        p.rxOverflow = d[1] & CAN_ERR_CRTL_RX_OVERFLOW;
        p.txOverflow = d[1] & CAN_ERR_CRTL_TX_OVERFLOW;
        p.rxWarning = d[1] & CAN_ERR_CRTL_RX_WARNING;
        p.txWarning = d[1] & CAN_ERR_CRTL_TX_WARNING;
        p.rxPassive = d[1] & CAN_ERR_CRTL_RX_PASSIVE;
        p.txPassive = d[1] & CAN_ERR_CRTL_TX_PASSIVE;
        p.backToActive = d[1] & CAN_ERR_CRTL_ACTIVE;
    }
    e.protocolViolation = c & CAN_ERR_PROT;
    if (e.protocolViolation) {
        auto& p = e.protocol;
        p.type = d[2];
        p.location = d[3];
        p.singleBit = d[2] & CAN_ERR_PROT_BIT;
        p.form = d[2] & CAN_ERR_PROT_FORM;
        p.stuff = d[2] & CAN_ERR_PROT_STUFF;
        p.dominantBit = d[2] & CAN_ERR_PROT_BIT0;
        p.recessiveBit = d[2] & CAN_ERR_PROT_BIT1;
        p.overload = d[2] & CAN_ERR_PROT_OVERLOAD;
        p.activeErrorAnnouncement = d[2] & CAN_ERR_PROT_ACTIVE;
        p.onTransmission = d[2] & CAN_ERR_PROT_TX;
    }
    e.transceiverProblem = c & CAN_ERR_TRX;
    if (e.transceiverProblem) e.transceiverStatus = d[4];
    e.noAck = c & CAN_ERR_ACK;
    e.busOff = c & CAN_ERR_BUSOFF;
    e.busError = c & CAN_ERR_BUSERROR;
    e.restarted = c & CAN_ERR_RESTARTED;
    e.countersValid = c & CAN_ERR_CNT;
    if (e.countersValid) {
        e.txErrorCount = d[6];
        e.rxErrorCount = d[7];
    }
    const auto& p = e.controller;
    e.errorPassive = p.rxPassive || p.txPassive ||
                     (e.countersValid &&
                      (e.txErrorCount >= CAN_ERROR_PASSIVE_THRESHOLD || e.rxErrorCount >= CAN_ERROR_PASSIVE_THRESHOLD));
    e.errorWarning = !e.errorPassive && (p.rxWarning || p.txWarning ||
                                         (e.countersValid && (e.txErrorCount >= CAN_ERROR_WARNING_THRESHOLD ||
                                                              e.rxErrorCount >= CAN_ERROR_WARNING_THRESHOLD)));
    return e;
}

const char* protocolLocationName(std::uint8_t location)
{
    switch (location) {
    case CAN_ERR_PROT_LOC_UNSPEC: return "unspecified";
    case CAN_ERR_PROT_LOC_SOF: return "start of frame";
    case CAN_ERR_PROT_LOC_ID28_21: return "ID bits 28-21 (SFF 10-3)";
    case CAN_ERR_PROT_LOC_ID20_18: return "ID bits 20-18 (SFF 2-0)";
    case CAN_ERR_PROT_LOC_SRTR: return "substitute RTR (SFF RTR)";
    case CAN_ERR_PROT_LOC_IDE: return "identifier extension";
    case CAN_ERR_PROT_LOC_ID17_13: return "ID bits 17-13";
    case CAN_ERR_PROT_LOC_ID12_05: return "ID bits 12-5";
    case CAN_ERR_PROT_LOC_ID04_00: return "ID bits 4-0";
    case CAN_ERR_PROT_LOC_RTR: return "RTR";
    case CAN_ERR_PROT_LOC_RES1: return "reserved bit 1";
    case CAN_ERR_PROT_LOC_RES0: return "reserved bit 0";
    case CAN_ERR_PROT_LOC_DLC: return "data length code";
    case CAN_ERR_PROT_LOC_DATA: return "data section";
    case CAN_ERR_PROT_LOC_CRC_SEQ: return "CRC sequence";
    case CAN_ERR_PROT_LOC_CRC_DEL: return "CRC delimiter";
    case CAN_ERR_PROT_LOC_ACK: return "ACK slot";
    case CAN_ERR_PROT_LOC_ACK_DEL: return "ACK delimiter";
    case CAN_ERR_PROT_LOC_EOF: return "end of frame";
    case CAN_ERR_PROT_LOC_INTERM: return "intermission";
    }
    return "unknown location";
}

const char* transceiverStatusName(std::uint8_t status)
{
    switch (status) {
    case CAN_ERR_TRX_UNSPEC: return "unspecified";
    case CAN_ERR_TRX_CANH_NO_WIRE: return "CANH no wire";
    case CAN_ERR_TRX_CANH_SHORT_TO_BAT: return "CANH short to BAT";
    case CAN_ERR_TRX_CANH_SHORT_TO_VCC: return "CANH short to VCC";
    case CAN_ERR_TRX_CANH_SHORT_TO_GND: return "CANH short to GND";
    case CAN_ERR_TRX_CANL_NO_WIRE: return "CANL no wire";
    case CAN_ERR_TRX_CANL_SHORT_TO_BAT: return "CANL short to BAT";
    case CAN_ERR_TRX_CANL_SHORT_TO_VCC: return "CANL short to VCC";
    case CAN_ERR_TRX_CANL_SHORT_TO_GND: return "CANL short to GND";
    case CAN_ERR_TRX_CANL_SHORT_TO_CANH: return "CANL short to CANH";
    }
    return "unknown transceiver status";
}

namespace {

void appendItem(std::string& s, const char* item)
{
    if (!s.empty()) s += "; ";
    s += item;
}

void appendList(std::string& s, const std::string& head, const std::string& items)
{
    if (!s.empty()) s += "; ";
    s += head + ": " + (items.empty() ? std::string("unspecified") : items);
}

void addWord(std::string& list, const char* word)
{
    if (!list.empty()) list += ", ";
    list += word;
}

} // namespace

std::string describeError(const CanErrorInfo& e)
{
    if (e.classes == 0) return "no error";
    std::string s;
    if (e.busOff) appendItem(s, "bus-off");
    if (e.restarted) appendItem(s, "controller restarted");
    if (e.controllerProblem) {
        std::string l;
        const auto& p = e.controller;
        if (p.rxOverflow) addWord(l, "RX buffer overflow");
        if (p.txOverflow) addWord(l, "TX buffer overflow");
        if (p.rxWarning) addWord(l, "RX error-warning");
        if (p.txWarning) addWord(l, "TX error-warning");
        if (p.rxPassive) addWord(l, "RX error-passive");
        if (p.txPassive) addWord(l, "TX error-passive");
        if (p.backToActive) addWord(l, "back to error-active");
        appendList(s, "controller", l);
    }
    if (e.protocolViolation) {
        std::string l;
        const auto& p = e.protocol;
        if (p.singleBit) addWord(l, "bit error");
        if (p.form) addWord(l, "form error");
        if (p.stuff) addWord(l, "stuff error");
        if (p.dominantBit) addWord(l, "unable to send dominant bit");
        if (p.recessiveBit) addWord(l, "unable to send recessive bit");
        if (p.overload) addWord(l, "bus overload");
        if (p.activeErrorAnnouncement) addWord(l, "active error announcement");
        if (p.onTransmission) addWord(l, "on transmission");
        if (l.empty()) l = "unspecified";
        l += std::string(" at ") + protocolLocationName(p.location);
        appendList(s, "protocol violation", l);
    }
    if (e.noAck) appendItem(s, "no ACK on transmission");
    if (e.lostArbitration) {
        appendItem(s, e.lostArbitrationBit < 0
                          ? "lost arbitration"
                          : ("lost arbitration at bit " + std::to_string(e.lostArbitrationBit)).c_str());
    }
    if (e.transceiverProblem) appendList(s, "transceiver", transceiverStatusName(e.transceiverStatus));
    if (e.txTimeout) appendItem(s, "TX timeout");
    if (e.busError) appendItem(s, "bus error");
    if (e.countersValid) {
        appendItem(s,
                   ("counters TX " + std::to_string(e.txErrorCount) + " RX " + std::to_string(e.rxErrorCount)).c_str());
    }
    const std::uint32_t unknown = e.classes & ~err::kAllClasses;
    if (unknown) {
        char buf[40];
        std::snprintf(buf, sizeof buf, "unknown classes 0x%X", static_cast<unsigned>(unknown));
        appendItem(s, buf);
    }
    return s;
}

BusState nextBusState(BusState before, const CanErrorInfo& e)
{
    if (e.busOff) return BusState::BusOff;
    if (e.restarted) return BusState::ErrorActive;
    if (e.errorPassive) return BusState::ErrorPassive;
    if (e.errorWarning) return BusState::ErrorWarning;
    // An explicit "back to active", or counters below the warning level, clear warning / passive.
    if (e.controller.backToActive) return BusState::ErrorActive;
    if (e.countersValid && before != BusState::BusOff) return BusState::ErrorActive;
    return before;
}

void applyErrorFrame(TransportStats& stats, const CanErrorInfo& info)
{
    ++stats.errorFrames;
    if (info.busOff) ++stats.busOffEvents;
    stats.state = nextBusState(stats.state, info);
}

CanFrame makeErrorFrame(std::uint32_t classes, std::array<std::uint8_t, 8> data)
{
    CanFrame f;
    f.error = true;
    f.id = classes & CAN_ERR_MASK;
    f.len = CAN_ERR_DLC;
    std::copy(data.begin(), data.end(), f.data.begin());
    return f;
}

} // namespace ns::can
