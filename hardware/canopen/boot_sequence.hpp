#pragma once
// The console's boot of the CANopen network, as a non-blocking state machine polled after each
// CanopenManager::processInput():
//   1. NMT reset communication (all nodes), then wait for the boot-up message of every node;
//   2. configure every node by expedited SDO (its own list of writes and verified reads; the
//      nodes are configured in parallel, each one object after the other);
//   3. NMT start (all nodes), then wait until every node's heartbeat reports Operational.
// An attempt that fails (a node that does not boot, an SDO timeout or abort, a wrong value, a
// node that does not become Operational within the boot timeout) is retried from step 1 up to
// the configured number of retries. The error names the node, the object and the reason, e.g.
// "node 0x13 (slave-leg-3) did not answer SDO 0x6060:00 (modes of operation) within 50 ms".
// Not real-time (builds strings on failure), but never blocks.
#include "hardware/canopen/canopen_manager.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace ns::canopen {

struct SdoStep {
    enum class Op : std::uint8_t { Write, VerifyEquals };
    Op op = Op::Write;
    std::uint16_t index = 0;
    std::uint8_t subIndex = 0;
    std::uint32_t value = 0; ///< to write, or the value expected
    std::uint8_t size = 4;   ///< bytes to write (1..4)
    const char* what = "";   ///< words for messages, e.g. "modes of operation"
};

struct BootOptions {
    std::int64_t bootTimeoutNs = 2'000'000'000; ///< per attempt: boot-ups, configuration, start
    std::int64_t sdoTimeoutNs = 50'000'000;
    int retries = 3; ///< further attempts after a failed one
};

enum class BootPhase : std::uint8_t { Idle, WaitBootUp, Configure, WaitOperational, Done, Failed };
const char* toString(BootPhase p);

class BootSequence {
public:
    /// plans[i] is the SDO configuration of manager node i.
    BootSequence(CanopenManager& manager, std::vector<std::vector<SdoStep>> plans, BootOptions options);

    void start(std::int64_t nowNs);
    /// Advances the sequence; returns the phase after the step.
    BootPhase poll(std::int64_t nowNs);

    BootPhase phase() const { return phase_; }
    int attempts() const { return attempts_; }
    /// Why the last attempt failed (kept when a retry succeeds, cleared by start()).
    const std::string& lastAttemptError() const { return attemptError_; }
    /// Final error once Failed: "boot failed after N attempts: <last reason>".
    const std::string& error() const { return error_; }

private:
    void beginAttempt(std::int64_t nowNs);
    void failAttempt(std::int64_t nowNs, std::string reason);
    bool stepConfigure(std::int64_t nowNs);
    bool startStep(std::size_t node, std::int64_t nowNs);
    std::string describeStep(std::size_t node, const SdoStep& s) const;

    CanopenManager& manager_;
    std::vector<std::vector<SdoStep>> plans_;
    BootOptions options_;
    BootPhase phase_ = BootPhase::Idle;
    int attempts_ = 0;
    std::int64_t deadlineNs_ = 0;
    std::vector<std::size_t> nextStep_;
    std::string attemptError_;
    std::string error_;
};

} // namespace ns::canopen
