// needlesteer bench-loop: the control loop's own timing on the simulated rig, in real time, next
// to a bare clock_nanosleep loop measured in the same run (ARCHITECTURE.md, "Know the floor").
//
// needlesteer bench-igtl: the OpenIGTLink server's cost (issue 13): the loop's timing on the
// simulated rig without clients, then with N clients on libopenigtlink's own client classes, and
// the server thread's CPU time.
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_options.hpp"
#include "core/rt/bare_timer_loop.hpp"
#include "hardware/igtl/igtl_feed.hpp"
#include "hardware/igtl/igtl_server.hpp"
#include "hardware/sim/sim_stack.hpp"

#include <atomic>
#include <chrono>
#include <cmath>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlPointMessage.h>
#include <igtlSensorMessage.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTransformMessage.h>
#include <thread>

namespace ns::cli {
namespace {

Json percentilesUs(const Percentiles& p)
{
    return {{"p50", tidy(p.p50 * 1e6)},
            {"p99", tidy(p.p99 * 1e6)},
            {"p999", tidy(p.p999 * 1e6)},
            {"max", tidy(p.max * 1e6)},
            {"mean", tidy(p.mean * 1e6)}};
}

double number(const Options& o, const std::string& name, double fallback, double min, double max)
{
    return numberOption(o, name, min, max).value_or(fallback);
}

/// An operator engaged in Align, moving the master slowly (the FK and IK work every cycle).
void engagedOperator(sim::SimStack& stack)
{
    const double handle = stack.simRig().groundTruth().handlePosition;
    stack.setWorldHook([&stack, handle, engaged = false](double t) mutable {
        if (!engaged && t > 0.05) {
            stack.loop().sendCommand({OperatorAction::Engage});
            engaged = true;
        }
        const double a = deg2rad(10) * std::sin(0.5 * t);
        stack.simRig().virtualOperator().setTargetPose(Vec3(a, 0.5 * a, 0), handle);
    });
}

int runBenchLoop(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--config", "--seconds", "--speed", "--spin-margin-us"}, {"--json"});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const Json config = valueOrRefuse(loadConfigJson(o));
    const double seconds = number(o, "--seconds", 10, 0.5, 3600);
    sim::SimStackOptions so;
    so.timeMode = LoopTimeMode::RealTime;
    so.speed = number(o, "--speed", 1, 0.1, 4);
    so.spinMargin = o.has("--spin-margin-us") ? number(o, "--spin-margin-us", 0, 0, 2000) * 1e-6 : -1;
    const std::unique_ptr<sim::SimStack> made = valueOrRefuse(sim::SimStack::create(config, so));
    sim::SimStack& stack = *made;
    if (const Status booted = stack.boot(); !booted.ok()) {
        ctx.err << "needlesteer bench-loop: " << booted.error().message() << "\n";
        return kExitRefused;
    }
    engagedOperator(stack);
    const RtSetupStatus rt = stack.start();
    if (rt.warning[0] != '\0') ctx.err << "needlesteer bench-loop: " << rt.warning.data() << "\n";
    const auto wallSeconds = seconds;
    std::this_thread::sleep_for(std::chrono::duration<double>(wallSeconds));
    stack.stop();
    const LoopStatsSummary ls = stack.loop().stats().summary();
    const double period = stack.period() / so.speed;
    const BareTimerLoopResult bare = measureBareTimerLoop(period, seconds, so.spinMargin >= 0 ? so.spinMargin : 0);
    Json out{
        {"rate_hz", tidy(1.0 / period)},
        {"seconds", seconds},
        {"cycles", ls.cycles},
        {"deadline_misses", ls.deadlineMisses},
        {"final_state", toString(stack.cycle().supervisor().state())},
        {"sched_fifo", rt.schedFifoGranted},
        {"loop", {{"period_error_us", percentilesUs(ls.periodError)}, {"compute_us", percentilesUs(ls.computeTime)}}},
        {"bare_timer_loop",
         {{"period_error_us", percentilesUs(bare.stats.periodError)}, {"deadline_misses", bare.stats.deadlineMisses}}}};
    ctx.out << (o.has("--json") ? out.dump() : out.dump(2)) << "\n";
    return kExitOk;
}

const CommandRegistration kBenchLoop{
    Command{"bench-loop", "measure the control loop's timing on the simulated rig, beside a bare timer loop",
            "usage: needlesteer bench-loop [--seconds S] [--speed N] [--spin-margin-us U] [--config FILE] [--json]\n\n"
            "Runs the real-time loop (1 kHz x N) on the simulated rig for S seconds (default 10) with an\n"
            "engaged operator moving the master, then a bare clock_nanosleep loop at the same period for as\n"
            "long, and prints both period-error percentiles (us) and the loop's compute time per cycle. The\n"
            "loop's own overhead is the difference between the two. Compute time includes the simulated\n"
            "rig's stepping, which runs on the loop thread in this mode.\n",
            runBenchLoop}};

/// One benchmark client on libopenigtlink's own ClientSocket and message classes (not the
/// project's code), on its own thread: reads whole messages (the library checks each CRC) and
/// counts them until the server closes the stream; `stop` set then means it was told to.
struct LibraryClient {
    std::uint64_t messages = 0;       ///< whole messages read
    std::uint64_t poses = 0;          ///< of them TRANSFORM NeedleTipToRobot (one per server tick)
    std::uint64_t bytes = 0;          ///< header and body bytes
    std::uint64_t unpackFailures = 0; ///< bodies the library refused (CRC, size)
    double seconds = 0;               ///< connected, by this client's steady clock
    std::string error;                ///< why it stopped before being told to, "" when it did not

    void run(int port, const std::atomic<bool>& stop, std::atomic<int>& ready);
};

::igtl::MessageBase::Pointer libraryBody(const std::string& type)
{
    if (type == "TRANSFORM") return ::igtl::TransformMessage::New().GetPointer();
    if (type == "STATUS") return ::igtl::StatusMessage::New().GetPointer();
    if (type == "POINT") return ::igtl::PointMessage::New().GetPointer();
    if (type == "STRING") return ::igtl::StringMessage::New().GetPointer();
    if (type == "SENSOR") return ::igtl::SensorMessage::New().GetPointer();
    return nullptr;
}

void LibraryClient::run(int port, const std::atomic<bool>& stop, std::atomic<int>& ready)
{
    auto socket = ::igtl::ClientSocket::New();
    const bool connected = socket->ConnectToServer("127.0.0.1", port) == 0;
    ++ready;
    if (!connected) {
        error = "cannot connect to 127.0.0.1:" + std::to_string(port);
        return;
    }
    socket->SetReceiveTimeout(1000);
    const auto start = std::chrono::steady_clock::now();
    for (;;) { // until the stream ends: the server closes it when the phase is over (`stop` set before)
        auto header = ::igtl::MessageHeader::New();
        header->InitPack();
        if (socket->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) {
            if (!stop) error = "the stream ended";
            break;
        }
        header->Unpack();
        ::igtl::MessageBase::Pointer body = libraryBody(header->GetDeviceType());
        const auto bodySize = static_cast<int>(header->GetBodySizeToRead());
        if (!body) {
            socket->Skip(bodySize, 0);
        } else {
            body->SetMessageHeader(header);
            body->AllocatePack();
            if (socket->Receive(body->GetPackBodyPointer(), body->GetPackBodySize()) != body->GetPackBodySize()) {
                if (!stop) error = "the stream ended inside a message";
                break;
            }
            if (!(body->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY))
                ++unpackFailures;
            else if (std::string(header->GetDeviceType()) == "TRANSFORM" &&
                     std::string(header->GetDeviceName()) == "NeedleTipToRobot")
                ++poses;
        }
        ++messages;
        bytes += static_cast<std::uint64_t>(header->GetPackSize() + bodySize);
    }
    seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    socket->CloseSocket();
}

struct BenchIgtlOptions {
    double seconds = 10; ///< per phase
    double rateHz = 30;  ///< the server's send rate
    int clients = 4;
};

/// One phase: a fresh simulated rig with its loop and a server, `clients` library clients.
struct IgtlPhase {
    LoopStatsSummary loop{};
    bool schedFifo = false;
    double seconds = 0;   ///< the measured window (wall clock)
    double serverCpu = 0; ///< the server thread's CPU time in the window, s
    igtl::ServerStats before, after;
    std::vector<LibraryClient> clients;
};

/// Waits up to 10 s until the clients have connected and the server has accepted them all.
bool waitForClients(const igtl::IgtlServer& server, const std::atomic<int>& ready, int clients)
{
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < until) {
        if (ready == clients && server.stats().clients == static_cast<std::size_t>(clients)) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
}

Result<IgtlPhase> runIgtlPhase(const Json& config, const BenchIgtlOptions& b, int clients, std::ostream& err)
{
    sim::SimStackOptions so;
    so.timeMode = LoopTimeMode::RealTime;
    Result<std::unique_ptr<sim::SimStack>> made = sim::SimStack::create(config, so);
    if (!made) return made.error();
    sim::SimStack& stack = **made;
    if (const Status booted = stack.boot(); !booted.ok()) return booted.error();
    engagedOperator(stack);
    igtl::SnapshotFeed feed;
    igtl::ServerConfig sc;
    sc.port = 0; // any free one
    sc.rateHz = b.rateHz;
    sc.maxClients = static_cast<std::size_t>(std::max(clients, 8));
    igtl::IgtlServer server(sc, [&](std::vector<std::uint8_t>& out) { feed.encode(stack.loop().snapshot(), out); });
    if (const Status s = server.start(); !s.ok()) return s.error();
    IgtlPhase phase;
    const RtSetupStatus rt = stack.start();
    if (rt.warning[0] != '\0') err << "needlesteer bench-igtl: " << rt.warning.data() << "\n";
    phase.schedFifo = rt.schedFifoGranted;
    std::atomic<bool> stop{false};
    std::atomic<int> ready{0};
    phase.clients.resize(static_cast<std::size_t>(clients));
    std::vector<std::thread> threads;
    for (LibraryClient& c : phase.clients)
        threads.emplace_back([&c, &stop, &ready, port = server.port()] { c.run(port, stop, ready); });
    const bool allConnected = waitForClients(server, ready, clients);
    const double cpu0 = server.threadCpuSeconds();
    phase.before = server.stats();
    const auto t0 = std::chrono::steady_clock::now();
    if (allConnected) std::this_thread::sleep_for(std::chrono::duration<double>(b.seconds));
    phase.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    phase.serverCpu = server.threadCpuSeconds() - cpu0;
    phase.after = server.stats();
    stop = true;
    server.stop(); // the clients see the stream end and return
    for (auto& t : threads)
        t.join();
    stack.stop();
    phase.loop = stack.loop().stats().summary();
    if (!allConnected)
        return Error{"OpenIGTLink clients",
                     std::to_string(ready.load()) + " of " + std::to_string(clients) + " connected within 10 s"};
    return phase;
}

Json clientJson(const LibraryClient& c)
{
    return {{"messages", c.messages},
            {"poses", c.poses},
            {"bytes", c.bytes},
            {"unpack_failures", c.unpackFailures},
            {"seconds", tidy(c.seconds)},
            {"pose_rate_hz", tidy(c.seconds > 0 ? static_cast<double>(c.poses) / c.seconds : 0)},
            {"error", c.error.empty() ? Json(nullptr) : Json(c.error)}};
}

Json phaseJson(const IgtlPhase& p)
{
    const std::uint64_t sent = p.after.sent - p.before.sent;
    Json j{{"cycles", p.loop.cycles},
           {"deadline_misses", p.loop.deadlineMisses},
           {"skipped_periods", p.loop.skippedPeriods},
           {"period_error_us", percentilesUs(p.loop.periodError)},
           {"seconds", tidy(p.seconds)},
           {"server_cpu_ms", tidy(p.serverCpu * 1e3)},
           {"server_cpu_ms_per_s", tidy(p.seconds > 0 ? p.serverCpu * 1e3 / p.seconds : 0)},
           {"server_cpu_us_per_message", sent > 0 ? Json(tidy(p.serverCpu * 1e6 / static_cast<double>(sent))) : Json()},
           {"server_ticks", p.after.ticks - p.before.ticks},
           {"messages_sent", sent},
           {"messages_dropped", p.after.dropped - p.before.dropped},
           {"clients", Json::array()}};
    for (const LibraryClient& c : p.clients)
        j["clients"].push_back(clientJson(c));
    return j;
}

int runBenchIgtl(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--config", "--seconds", "--rate", "--clients"}, {"--json"});
    if (!o.positional.empty()) throw UsageError("unexpected argument '" + o.positional.front() + "'");
    const Json config = valueOrRefuse(loadConfigJson(o));
    BenchIgtlOptions b;
    b.seconds = number(o, "--seconds", 10, 0.5, 3600);
    b.rateHz = number(o, "--rate", 30, 1, 1000);
    b.clients = static_cast<int>(unsignedOption(o, "--clients", 1, 8).value_or(4));
    Json out{{"seconds", b.seconds},
             {"clients", b.clients},
             {"igtl_rate_hz", tidy(b.rateHz)},
             {"server_cpu_clock", "the server thread's CLOCK_THREAD_CPUTIME_ID (pthread_getcpuclockid)"}};
    for (const int n : {0, b.clients}) {
        const Result<IgtlPhase> phase = runIgtlPhase(config, b, n, ctx.err);
        if (!phase.ok()) {
            ctx.err << "needlesteer bench-igtl: " << phase.error().message() << "\n";
            return kExitRefused;
        }
        out["sched_fifo"] = phase->schedFifo;
        out[n == 0 ? "without_clients" : "with_clients"] = phaseJson(*phase);
    }
    ctx.out << (o.has("--json") ? out.dump() : out.dump(2)) << "\n";
    return kExitOk;
}

const CommandRegistration kBenchIgtl{
    Command{"bench-igtl", "measure the OpenIGTLink server's CPU cost and its effect on the loop's timing",
            "usage: needlesteer bench-igtl [--clients N] [--rate HZ] [--seconds S] [--config FILE] [--json]\n\n"
            "Runs the real-time loop on the simulated rig (an engaged operator moving the master) with the\n"
            "OpenIGTLink server fed from its snapshot, twice for S seconds each (default 10): without clients,\n"
            "then with N clients (1..8, default 4) on libopenigtlink's own ClientSocket and message classes,\n"
            "each in its own thread of this process, counting what it receives. The server sends at HZ\n"
            "(1..1000, default 30). Prints, for each phase, the loop's period error (us: p50, p99, p999, max,\n"
            "mean), deadline misses and skipped periods (over the phase's whole run, the clients' connecting\n"
            "included); over the S seconds measured: the server thread's CPU time (its own\n"
            "CLOCK_THREAD_CPUTIME_ID, not the process's) in ms, per second and per message sent, its ticks,\n"
            "the messages sent and dropped; and each client's messages, NeedleTipToRobot poses (one per server\n"
            "tick), bytes, unpack failures and pose rate over its own connected time.\n",
            runBenchIgtl}};

} // namespace
} // namespace ns::cli
