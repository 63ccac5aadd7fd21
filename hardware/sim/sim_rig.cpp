#include "hardware/sim/sim_rig.hpp"

#include "core/config/config_error.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdlib>

namespace ns::sim {

namespace {

std::vector<std::string> splitSpec(const std::string& s)
{
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (;;) {
        const auto colon = s.find(':', start);
        parts.push_back(s.substr(start, colon - start));
        if (colon == std::string::npos) break;
        start = colon + 1;
    }
    return parts;
}

} // namespace

SimRig::SimRig(const Json& config, SimRigOptions options) : options_(std::move(options))
{
    clock_ = options_.clock ? options_.clock : std::make_shared<can::MonotonicClock>();
    layout_ = rig::RigLayout::fromJson(config);
    for (const auto& b : layout_.buses) {
        can::BitTiming t;
        t.model = options_.modelBitTiming;
        t.nominalBitrate = b.nominalBitrate;
        t.dataBitrate = b.dataBitrate;
        t.fd = b.fd;
        auto bus = can::VirtualBus::create("vbus-" + b.name, t, clock_, options_.busQueueCapacity);
        simEndpoints_.push_back(bus->connect("sim-" + b.name));
        transports_.push_back(simEndpoints_.back().get());
        vbuses_.push_back(std::move(bus));
    }
    build(config);
}

SimRig::SimRig(const Json& config, rig::RigLayout layout, std::vector<can::CanTransport*> buses, SimRigOptions options)
    : layout_(std::move(layout)), options_(std::move(options))
{
    clock_ = options_.clock ? options_.clock : std::make_shared<can::MonotonicClock>();
    transports_ = std::move(buses);
    build(config);
}

Result<std::unique_ptr<SimRig>> SimRig::create(const Json& config, SimRigOptions options)
{
    return configResult([&] { return std::unique_ptr<SimRig>(new SimRig(config, std::move(options))); });
}

Result<std::unique_ptr<SimRig>> SimRig::create(const Json& config, std::vector<can::CanTransport*> buses,
                                               SimRigOptions options)
{
    Result<rig::RigLayout> layout = configResult([&] { return rig::RigLayout::fromJson(config); });
    if (!layout) return layout.error();
    if (buses.size() != layout->buses.size()) {
        return Error{"can.buses", "the simulated rig got " + std::to_string(buses.size()) + " transports for " +
                                      std::to_string(layout->buses.size()) + " buses"};
    }
    return configResult([&] {
        return std::unique_ptr<SimRig>(new SimRig(config, std::move(*layout), std::move(buses), std::move(options)));
    });
}

SimRig::~SimRig() = default;

namespace {

/// The simulated node of layout entry `n` (index i): CSP legs start at the home pose's lengths.
std::unique_ptr<SimNode> makeNode(const rig::NodeLayout& n, std::size_t i, const SlaveInverseResult& ik,
                                  SimMaster& master, const PhantomParams& phantom, std::uint64_t seed)
{
    std::unique_ptr<SimNode> node;
    switch (n.kind) {
    case rig::NodeKind::LegCsp:
    case rig::NodeKind::NeedleCsp: {
        CspDriveParams p;
        p.countsPerUnit = n.countsPerUnit;
        p.maxVelocity = n.maxVelocity;
        p.maxAcceleration = n.maxAcceleration;
        p.lagTimeConstant = n.lagTimeConstant;
        p.followingError = n.followingError;
        p.positionMin = n.positionMin;
        p.positionMax = n.positionMax;
        p.initialPosition = n.kind == rig::NodeKind::LegCsp
                                ? ik.legs[static_cast<int>(i - static_cast<std::size_t>(RigNode::SlaveLeg1))]
                                : 0.0;
        node = std::make_unique<SimCspDrive>(n.name, n.id, p);
        break;
    }
    case rig::NodeKind::JointCst:
    case rig::NodeKind::HandleCst: {
        CstDriveParams p;
        p.countsPerUnit = n.countsPerUnit;
        p.ratedTorque = n.ratedTorque;
        p.pinionRadius = n.pinionRadius;
        p.channel = n.kind == rig::NodeKind::HandleCst
                        ? SimMaster::kHandleChannel
                        : static_cast<int>(i - static_cast<std::size_t>(RigNode::MasterJoint1));
        node = std::make_unique<SimCstDrive>(n.name, n.id, p, master);
        break;
    }
    case rig::NodeKind::ForceSensor: {
        ForceSensorParams p;
        p.range = n.rangeN;
        p.noiseRms = phantom.noiseRms;
        p.bias = phantom.bias;
        p.seed = seed;
        node = std::make_unique<SimForceSensor>(n.name, n.id, p);
        break;
    }
    }
    return node;
}

} // namespace

void SimRig::build(const Json& config)
{
    const JsonReader root(config, "");
    slaveGeometry_ = SlaveGeometry::fromJson(root.object("slave"));
    masterGeometry_ = MasterGeometry::fromJson(root.object("master"));
    tissue_ = TissueModel(PhantomParams::fromJson(root.object("phantom")));
    const PhantomParams& phantom = tissue_.params();

    SimMasterParams mp;
    mp.handleStroke = masterGeometry_.handleStroke;
    for (int m = 0; m < 4; ++m)
        mp.countsPerRad[static_cast<std::size_t>(m)] =
            layout_.node(static_cast<RigNode>(static_cast<int>(RigNode::MasterJoint1) + m)).countsPerUnit;
    mp.handleCountsPerM = layout_.node(RigNode::MasterHandle).countsPerUnit;
    master_ = std::make_unique<SimMaster>(masterGeometry_, mp);
    master_->setPose(Vec3::Zero(), 0.0);
    master_->op().setTargetPose(Vec3::Zero(), 0.0);

    SlavePose home;
    home.d = slaveGeometry_.plateDistanceNominal;
    const SlaveInverseResult ik = solveSlaveInverse(slaveGeometry_, home);
    if (ik.status != SlaveStatus::Ok) {
        throw ConfigError("slave", std::string("the home pose is not reachable: ") + toString(ik.status));
    }
    fkState_.previous = home;
    fkState_.valid = true;

    nodesOnBus_.assign(layout_.buses.size(), {});
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const rig::NodeLayout& n = layout_.nodes[i];
        std::unique_ptr<SimNode> node = makeNode(n, i, ik, *master_, phantom, options_.seed);
        if (n.kind == rig::NodeKind::ForceSensor) sensor_ = static_cast<SimForceSensor*>(node.get());
        node->attach(transports_[static_cast<std::size_t>(n.bus)], layout_.buses[static_cast<std::size_t>(n.bus)].fd);
        node->setSyncCobId(layout_.syncCobId);
        nodesOnBus_[static_cast<std::size_t>(n.bus)].push_back(node.get());
        nodes_[i] = std::move(node);
    }
    const std::int64_t now = clock_->nowNs();
    for (auto& n : nodes_)
        n->powerOn(now);
    updatePhysics(0.0);
}

std::vector<std::unique_ptr<can::VirtualEndpoint>> SimRig::connectConsole(const std::string& name)
{
    std::vector<std::unique_ptr<can::VirtualEndpoint>> eps;
    for (std::size_t b = 0; b < vbuses_.size(); ++b)
        eps.push_back(vbuses_[b]->connect(name + "-" + layout_.buses[b].name));
    return eps;
}

std::shared_ptr<can::VirtualBus> SimRig::virtualBus(int i) const
{
    if (i < 0 || static_cast<std::size_t>(i) >= vbuses_.size()) return nullptr;
    return vbuses_[static_cast<std::size_t>(i)];
}

// Contract of cspDrive / cstDrive: `n` is a node of that kind. The layout gives every role its
// kind (rig_layout refuses a configuration that does not), so another node is a programming
// error in the caller, not an input: asserted, not an error path.
SimCspDrive& SimRig::cspDrive(RigNode n)
{
    auto* d = dynamic_cast<SimCspDrive*>(nodes_[static_cast<std::size_t>(n)].get());
    assert(d && "SimRig::cspDrive: a slave leg or the needle drive only");
    return *d;
}

SimCstDrive& SimRig::cstDrive(RigNode n)
{
    auto* d = dynamic_cast<SimCstDrive*>(nodes_[static_cast<std::size_t>(n)].get());
    assert(d && "SimRig::cstDrive: a master joint or the handle only");
    return *d;
}

void SimRig::step(double dt)
{
    const std::int64_t now = clock_->nowNs();
    can::CanFrame f;
    for (std::size_t b = 0; b < transports_.size(); ++b) {
        // Bounded so that a flooded bus cannot stall the simulation.
        for (int k = 0; k < 4096 && transports_[b]->receive(f); ++k) {
            for (SimNode* n : nodesOnBus_[b])
                n->handleFrame(f, now);
        }
    }
    for (auto& n : nodes_)
        n->poll(now);
    updatePhysics(dt);
}

void SimRig::updatePhysics(double dt)
{
    if (dt > 0) {
        for (auto& n : nodes_)
            n->step(dt);
        master_->step(dt);
        time_ += dt;
    }
    Vec4 legs;
    for (int i = 0; i < 4; ++i)
        legs[i] = cspDrive(static_cast<RigNode>(static_cast<int>(RigNode::SlaveLeg1) + i)).position();
    const SimCspDrive& needle = cspDrive(RigNode::NeedleDrive);
    const SlaveForwardResult fk = solveSlaveForward(slaveGeometry_, legs, fkState_);
    truth_.slaveFkStatus = fk.status;
    if (fk.status != SlaveStatus::NotConverged && fk.status != SlaveStatus::InvalidInput &&
        fk.status != SlaveStatus::NearSingular) {
        truth_.slavePose = fk.pose;
    }
    truth_.legLengths = legs;
    truth_.needleDepth = needle.position();
    truth_.needleVelocity = needle.velocity();
    truth_.tip = needleTip(truth_.slavePose, truth_.needleDepth);
    const Vec3 axisIntoBody = -(eulerXyz(truth_.slavePose.mu) * Vec3::UnitZ());
    truth_.needleForce = tissue_.step(Vec3::Zero(), axisIntoBody, truth_.needleDepth, truth_.needleVelocity, dt);
    truth_.tissue = tissue_.current();
    sensor_->setTrueForce(truth_.needleForce);
    truth_.masterMu = master_->mu();
    truth_.handlePosition = master_->handle();
    truth_.masterJoints = master_->jointAngles();
}

int SimRig::findNode(const std::string& token) const
{
    for (std::size_t i = 0; i < kRigNodeCount; ++i)
        if (layout_.nodes[i].name == token) return static_cast<int>(i);
    // An id: decimal (19) or hexadecimal with 0x (0x13); never octal ("010" is 10).
    if (const auto id = parseUnsignedDecOrHex(token, 0, 127)) {
        for (std::size_t i = 0; i < kRigNodeCount; ++i)
            if (static_cast<std::uint64_t>(layout_.nodes[i].id) == *id) return static_cast<int>(i);
    }
    return -1;
}

namespace {

struct FaultName {
    const char* name;
    SimFaultType type;
    const char* args; ///< "", "NODE", "BUS", "CHAIN", "PERCENT", "MS", "NODE:INDEX", "CHAIN:DEG"
};

constexpr FaultName kFaultNames[] = {
    {"heartbeat-loss", SimFaultType::HeartbeatLoss, "NODE"},
    {"drive-fault", SimFaultType::DriveFault, "NODE"},
    {"sdo-silent", SimFaultType::SdoSilent, "NODE"},
    {"sdo-ignore", SimFaultType::SdoIgnore, "NODE:INDEX"},
    {"power-off", SimFaultType::PowerOff, "NODE"},
    {"pdo-silent", SimFaultType::PdoSilent, "NODE"},
    {"bus-off", SimFaultType::BusOff, "BUS"},
    {"bus-recover", SimFaultType::BusRecover, "BUS"},
    {"frame-loss", SimFaultType::FrameLoss, "PERCENT"},
    {"frame-delay", SimFaultType::FrameDelay, "MS"},
    {"encoder-stuck", SimFaultType::EncoderStuck, "CHAIN"},
    {"encoder-jump", SimFaultType::EncoderJump, "CHAIN:DEG"},
    {"force-overload", SimFaultType::ForceOverload, ""},
    {"force-nan", SimFaultType::ForceNan, ""},
    {"force-stale", SimFaultType::ForceStale, ""},
    {"force-silent", SimFaultType::ForceSilent, ""},
};

std::string faultList()
{
    std::string s;
    for (const auto& f : kFaultNames)
        s += (s.empty() ? "" : ", ") + std::string(f.name) + (*f.args ? ":" + std::string(f.args) : "");
    return s;
}

} // namespace

namespace {

/// The NODE, BUS, CHAIN, PERCENT or MS argument of `f` (the first one), from `token`; `node` and
/// `bus` are the configuration's node and bus of that name (-1: none).
std::optional<Error> parseTarget(const std::string& args, const std::string& token, int node, int bus, SimFault& f)
{
    std::string why;
    if (args.rfind("NODE", 0) == 0) {
        f.target = node;
        if (f.target < 0) return Error{"", "node " + quoteToken(token) + " is not a node of the configuration"};
    } else if (args == "BUS") {
        f.target = bus;
        if (f.target < 0) return Error{"", "bus " + quoteToken(token) + " is not a bus of the configuration"};
    } else if (args.rfind("CHAIN", 0) == 0) {
        const auto c = parseUnsigned(token, 1, 4, &why);
        if (!c) return Error{"", "chain " + quoteToken(token) + " " + why};
        f.target = static_cast<int>(*c) - 1;
    } else if (args == "PERCENT" || args == "MS") {
        const auto v = parseDecimal(token, 0, args == "PERCENT" ? 100 : 1000, &why);
        if (!v)
            return Error{"", std::string(args == "PERCENT" ? "loss (percent) " : "delay (ms) ") + quoteToken(token) +
                                 " " + why};
        f.value = *v;
    }
    return std::nullopt;
}

/// The second argument (INDEX of NODE:INDEX, DEG of CHAIN:DEG), from `token`.
std::optional<Error> parseSecond(const std::string& args, const std::string& token, SimFault& f)
{
    std::string why;
    if (args == "NODE:INDEX") {
        const auto index = parseUnsignedDecOrHex(token, 0, 0xFFFF, &why);
        if (!index) return Error{"", "object index " + quoteToken(token) + " " + why};
        f.index = static_cast<std::int32_t>(*index);
    } else if (args == "CHAIN:DEG") {
        // Within a turn: the encoder counts of a bigger jump would not fit the 32-bit position.
        const auto v = parseDecimal(token, -360, 360, &why);
        if (!v) return Error{"", "angle (degrees) " + quoteToken(token) + " " + why};
        f.value = *v;
    }
    return std::nullopt;
}

} // namespace

Result<SimFault> SimRig::parseFault(const std::string& spec) const
{
    const auto p = splitSpec(spec);
    const FaultName* fn = nullptr;
    for (const auto& f : kFaultNames)
        if (p[0] == f.name) fn = &f;
    const std::string what = "fault " + quoteToken(spec);
    if (!fn) return Error{"", "unknown fault " + quoteToken(spec) + " (" + faultList() + ")"};
    const std::string args = fn->args;
    const std::size_t want = args.empty() ? 0 : 1 + static_cast<std::size_t>(std::count(args.begin(), args.end(), ':'));
    if (p.size() != want + 1) return Error{what, std::string(fn->name) + " takes " + (want ? args : "no argument")};
    SimFault f;
    f.type = fn->type;
    f.text = spec;
    if (want >= 1)
        if (auto e = parseTarget(args, p[1], findNode(p[1]), layout_.busIndex(p[1]), f)) return Error{what, e->why};
    if (f.type == SimFaultType::DriveFault &&
        !dynamic_cast<SimDrive*>(nodes_[static_cast<std::size_t>(f.target)].get()))
        return Error{what, "node " + quoteToken(p[1]) + " is not a drive"};
    if (want == 2)
        if (auto e = parseSecond(args, p[2], f)) return Error{what, e->why};
    if ((args == "BUS" || args == "PERCENT" || args == "MS") && vbuses_.empty())
        return Error{what, "bus faults need the in-process virtual bus"};
    return f;
}

void SimRig::apply(const SimFault& f)
{
    const auto t = static_cast<std::size_t>(std::max(0, f.target));
    switch (f.type) {
    case SimFaultType::HeartbeatLoss: nodes_[t]->faults().heartbeatSilent = true; break;
    case SimFaultType::SdoSilent: nodes_[t]->faults().sdoSilent = true; break;
    case SimFaultType::PowerOff: nodes_[t]->faults().powerOff = true; break;
    case SimFaultType::PdoSilent: nodes_[t]->faults().pdoSilent = true; break;
    case SimFaultType::DriveFault:
        if (auto* d = dynamic_cast<SimDrive*>(nodes_[t].get())) d->injectFault();
        break;
    case SimFaultType::SdoIgnore: nodes_[t]->faults().sdoIgnoreIndex = f.index; break;
    case SimFaultType::BusOff:
    case SimFaultType::BusRecover: vbuses_[t]->setBusOff(f.type == SimFaultType::BusOff); break;
    case SimFaultType::FrameLoss:
        for (std::size_t b = 0; b < vbuses_.size(); ++b)
            vbuses_[b]->setDropProbability(f.value / 100.0, static_cast<std::uint32_t>(options_.seed + b));
        break;
    case SimFaultType::FrameDelay:
        for (auto& bus : vbuses_)
            bus->setExtraDelay(static_cast<std::int64_t>(std::llround(f.value * 1e6)));
        break;
    case SimFaultType::EncoderStuck: master_->setEncoderStuck(f.target, true); break;
    case SimFaultType::EncoderJump: master_->setEncoderJump(f.target, deg2rad(f.value)); break;
    case SimFaultType::ForceOverload: sensor_->setForcedOverload(true); break;
    case SimFaultType::ForceNan: sensor_->setSensorFault(true); break;
    case SimFaultType::ForceStale: sensor_->setCounterFrozen(true); break;
    case SimFaultType::ForceSilent: sensor_->faults().pdoSilent = true; break;
    }
}

Status SimRig::inject(const std::string& spec)
{
    const Result<SimFault> f = parseFault(spec);
    if (!f) return f.error();
    apply(*f);
    return {};
}

void SimRig::clearFaults()
{
    for (auto& b : vbuses_) {
        b->setBusOff(false);
        b->setDropProbability(0.0);
        b->setExtraDelay(0);
    }
    for (auto& n : nodes_)
        n->faults() = SimNodeFaults{};
    master_->clearEncoderFaults();
    sensor_->setForcedOverload(false);
    sensor_->setSensorFault(false);
    sensor_->setCounterFrozen(false);
}

} // namespace ns::sim
