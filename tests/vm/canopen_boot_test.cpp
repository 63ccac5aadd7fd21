// Inside the VM: the console's CANopen boot over real SocketCAN against the simulated rig
// running as a SEPARATE PROCESS on the same interfaces (master bus on vcan0, slave bus on
// vcan3, both CAN FD). Checks: every node booted, configured by SDO, Operational, drives
// enabled; hold commands flow for half a second with heartbeats; when the rig process is
// killed, the console detects the lost heartbeats. Prints "PASS canopen-boot" on success.
#include "hardware/can/socketcan_transport.hpp"
#include "hardware/rig/canopen_rig.hpp"
#include "hardware/sim/sim_rig.hpp"
#include "vm_default_config.hpp"

#include <csignal>
#include <cstdio>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>

using namespace ns;

namespace {

int failures = 0;
void check(bool ok, const char* what)
{
    std::printf("%s %s\n", ok ? "ok  " : "FAIL", what);
    if (!ok) ++failures;
}

const char* kInterfaces[2] = {"vcan0", "vcan3"};

[[noreturn]] void runRig(const Json& config)
{
    can::SocketCanTransport master, slave;
    if (!master.open(kInterfaces[0], {true}).ok() || !slave.open(kInterfaces[1], {true}).ok()) _exit(3);
    auto made = sim::SimRig::create(config, {&master, &slave});
    if (!made) {
        std::printf("FAIL simulated rig: %s\n", made.error().message().c_str());
        _exit(4);
    }
    sim::SimRig& rig = **made;
    const auto period = std::chrono::duration<double>(rig.layout().period);
    auto next = std::chrono::steady_clock::now();
    for (;;) {
        rig.step(rig.layout().period);
        next += std::chrono::duration_cast<std::chrono::steady_clock::duration>(period);
        std::this_thread::sleep_until(next);
    }
}

} // namespace

int main()
{
    const Json config = parseJsonText(kDefaultRigConfig, "embedded default-rig.json").value();
    const pid_t child = fork();
    if (child == 0) runRig(config);
    check(child > 0, "rig process started");

    can::SocketCanTransport master, slave;
    check(master.open(kInterfaces[0], {true}).ok(), "console opens vcan0 (FD)");
    check(slave.open(kInterfaces[1], {true}).ok(), "console opens vcan3 (FD)");
    can::MonotonicClock clock;
    // Generous waits: the guest runs under software emulation.
    rig::CanopenRigOptions options;
    options.activateTimeout = 5.0;
    rig::RigLayout layout = rig::RigLayout::fromJson(config);
    layout.bootTimeout = std::max(layout.bootTimeout, 10.0);
    rig::CanopenRig rig(layout, {&master, &slave}, clock, options);
    const bool configured = rig.configure() == RigResult::Ok;
    if (!configured) std::printf("configure: %s\n", rig.lastError().c_str());
    check(configured, "boot: reset, boot-up, SDO configuration, start, SYNC");
    const bool active = configured && rig.activate() == RigResult::Ok;
    if (configured && !active) std::printf("activate: %s\n", rig.lastError().c_str());
    check(active, "drives enabled (CiA 402 operation enabled)");

    RigState s{};
    rig.read(s);
    RigCommand hold{};
    hold.legTarget = s.legLength;
    hold.needleDepthTarget = s.needleDepth;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(500);
    while (std::chrono::steady_clock::now() < until) {
        rig.read(s);
        rig.write(hold);
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    bool allOperational = true;
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        if (s.nodes[i].nmt != NmtState::Operational) {
            std::printf("node %s is %s\n", toString(static_cast<RigNode>(i)), toString(s.nodes[i].nmt));
            allOperational = false;
        }
    }
    check(allOperational, "all 11 nodes Operational after half a second of cycles");
    check(s.legLength[0] > 0.04 && s.legLength[0] < 0.13, "leg lengths decoded from the TPDOs");

    kill(child, SIGKILL);
    waitpid(child, nullptr, 0);
    bool lost = false;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(3);
    while (!lost && std::chrono::steady_clock::now() < deadline) {
        rig.read(s);
        rig.write(hold);
        lost = !s.nodes[static_cast<std::size_t>(RigNode::NeedleDrive)].heartbeatOk;
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    check(lost, "the rig process killed: the console sees the needle drive's heartbeat lost");
    std::printf("%s canopen-boot (%d failures)\n", failures == 0 ? "PASS" : "FAIL", failures);
    return failures == 0 ? 0 : 1;
}
