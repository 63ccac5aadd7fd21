#include "hardware/sim/sim_rig.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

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

bool parseNumber(const std::string& s, double& out)
{
    if (s.empty()) return false;
    char* end = nullptr;
    out = std::strtod(s.c_str(), &end);
    return end && *end == '\0' && std::isfinite(out);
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

SimRig::SimRig(const Json& config, std::vector<can::CanTransport*> buses, SimRigOptions options)
    : options_(std::move(options))
{
    clock_ = options_.clock ? options_.clock : std::make_shared<can::MonotonicClock>();
    layout_ = rig::RigLayout::fromJson(config);
    if (buses.size() != layout_.buses.size()) {
        throw ConfigError("can.buses", "the simulated rig got " + std::to_string(buses.size()) + " transports for " +
                                           std::to_string(layout_.buses.size()) + " buses");
    }
    transports_ = std::move(buses);
    build(config);
}

SimRig::~SimRig() = default;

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
            node = std::make_unique<SimCstDrive>(n.name, n.id, p, *master_);
            break;
        }
        case rig::NodeKind::ForceSensor: {
            ForceSensorParams p;
            p.range = n.rangeN;
            p.noiseRms = phantom.noiseRms;
            p.bias = phantom.bias;
            p.seed = options_.seed;
            auto s = std::make_unique<SimForceSensor>(n.name, n.id, p);
            sensor_ = s.get();
            node = std::move(s);
            break;
        }
        }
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

SimCspDrive& SimRig::cspDrive(RigNode n)
{
    auto* d = dynamic_cast<SimCspDrive*>(nodes_[static_cast<std::size_t>(n)].get());
    if (!d) throw std::logic_error(std::string(toString(n)) + " is not a CSP drive");
    return *d;
}

SimCstDrive& SimRig::cstDrive(RigNode n)
{
    auto* d = dynamic_cast<SimCstDrive*>(nodes_[static_cast<std::size_t>(n)].get());
    if (!d) throw std::logic_error(std::string(toString(n)) + " is not a CST drive");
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
    char* end = nullptr;
    const long id = std::strtol(token.c_str(), &end, 0);
    if (!token.empty() && end && *end == '\0') {
        for (std::size_t i = 0; i < kRigNodeCount; ++i)
            if (layout_.nodes[i].id == id) return static_cast<int>(i);
    }
    return -1;
}

bool SimRig::inject(const std::string& spec, std::string& error)
{
    const auto p = splitSpec(spec);
    const std::string& kind = p[0];
    auto needArgs = [&](std::size_t n) {
        if (p.size() != n + 1) {
            error = "fault \"" + spec + "\": " + kind + " takes " + std::to_string(n) + " argument(s)";
            return false;
        }
        return true;
    };
    auto nodeArg = [&](int& idx) {
        idx = findNode(p[1]);
        if (idx < 0) error = "fault \"" + spec + "\": unknown node \"" + p[1] + "\"";
        return idx >= 0;
    };
    auto busArg = [&](int& b) {
        b = layout_.busIndex(p[1]);
        if (b < 0) {
            error = "fault \"" + spec + "\": unknown bus \"" + p[1] + "\"";
            return false;
        }
        if (vbuses_.empty()) {
            error = "fault \"" + spec + "\": bus faults need the in-process virtual bus";
            return false;
        }
        return true;
    };
    auto chainArg = [&](int& c) {
        double v = 0;
        if (!parseNumber(p[1], v) || v != std::floor(v) || v < 1 || v > 4) {
            error = "fault \"" + spec + "\": chain must be 1..4";
            return false;
        }
        c = static_cast<int>(v) - 1;
        return true;
    };
    int idx = -1;
    if (kind == "heartbeat-loss" || kind == "drive-fault" || kind == "sdo-silent" || kind == "power-off" ||
        kind == "pdo-silent") {
        if (!needArgs(1) || !nodeArg(idx)) return false;
        SimNode& n = *nodes_[static_cast<std::size_t>(idx)];
        if (kind == "heartbeat-loss") n.faults().heartbeatSilent = true;
        if (kind == "sdo-silent") n.faults().sdoSilent = true;
        if (kind == "power-off") n.faults().powerOff = true;
        if (kind == "pdo-silent") n.faults().pdoSilent = true;
        if (kind == "drive-fault") {
            auto* d = dynamic_cast<SimDrive*>(&n);
            if (!d) {
                error = "fault \"" + spec + "\": " + n.name() + " is not a drive";
                return false;
            }
            d->injectFault();
        }
        return true;
    }
    if (kind == "sdo-ignore") {
        if (!needArgs(2) || !nodeArg(idx)) return false;
        char* end = nullptr;
        const long index = std::strtol(p[2].c_str(), &end, 0);
        if (p[2].empty() || *end != '\0' || index < 0 || index > 0xFFFF) {
            error = "fault \"" + spec + "\": bad object index \"" + p[2] + "\"";
            return false;
        }
        nodes_[static_cast<std::size_t>(idx)]->faults().sdoIgnoreIndex = static_cast<std::int32_t>(index);
        return true;
    }
    if (kind == "bus-off" || kind == "bus-recover") {
        int b = -1;
        if (!needArgs(1) || !busArg(b)) return false;
        vbuses_[static_cast<std::size_t>(b)]->setBusOff(kind == "bus-off");
        return true;
    }
    if (kind == "frame-loss" || kind == "frame-delay") {
        double v = 0;
        if (!needArgs(1)) return false;
        if (!parseNumber(p[1], v) || v < 0 || (kind == "frame-loss" && v > 100)) {
            error = "fault \"" + spec + "\": expected " +
                    (kind == "frame-loss" ? std::string("a percentage 0..100") : std::string("a delay in ms >= 0"));
            return false;
        }
        if (vbuses_.empty()) {
            error = "fault \"" + spec + "\": bus faults need the in-process virtual bus";
            return false;
        }
        for (std::size_t b = 0; b < vbuses_.size(); ++b) {
            if (kind == "frame-loss") {
                vbuses_[b]->setDropProbability(v / 100.0, static_cast<std::uint32_t>(options_.seed + b));
            } else {
                vbuses_[b]->setExtraDelay(static_cast<std::int64_t>(std::llround(v * 1e6)));
            }
        }
        return true;
    }
    if (kind == "encoder-stuck") {
        int c = -1;
        if (!needArgs(1) || !chainArg(c)) return false;
        master_->setEncoderStuck(c, true);
        return true;
    }
    if (kind == "encoder-jump") {
        int c = -1;
        double deg = 0;
        if (!needArgs(2) || !chainArg(c)) return false;
        if (!parseNumber(p[2], deg)) {
            error = "fault \"" + spec + "\": bad angle \"" + p[2] + "\" (degrees)";
            return false;
        }
        master_->setEncoderJump(c, deg2rad(deg));
        return true;
    }
    if (kind == "force-overload" || kind == "force-nan" || kind == "force-stale" || kind == "force-silent") {
        if (!needArgs(0)) return false;
        if (kind == "force-overload") sensor_->setForcedOverload(true);
        if (kind == "force-nan") sensor_->setSensorFault(true);
        if (kind == "force-stale") sensor_->setCounterFrozen(true);
        if (kind == "force-silent") sensor_->faults().pdoSilent = true;
        return true;
    }
    error = "unknown fault \"" + spec +
            "\" (heartbeat-loss:NODE, drive-fault:NODE, sdo-silent:NODE, sdo-ignore:NODE:INDEX, power-off:NODE, "
            "pdo-silent:NODE, bus-off:BUS, bus-recover:BUS, frame-loss:PERCENT, frame-delay:MS, encoder-stuck:CHAIN, "
            "encoder-jump:CHAIN:DEG, force-overload, force-nan, force-stale, force-silent)";
    return false;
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
