#include "hardware/sim/tissue_model.hpp"

#include "core/config/json_checks.hpp"

#include <cmath>
#include <limits>
#include <sstream>

namespace ns::sim {
namespace {

constexpr double kEps = 1e-12;                              // m, boundary tolerance along the path
constexpr double kFar = std::numeric_limits<double>::max(); // "never" along the path
constexpr double kMinCosine = 1e-6; // the needle line must point into the body at least this much

std::string show(double v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

double overlap(double a0, double a1, double b0, double b1)
{
    return std::max(0.0, std::min(a1, b1) - std::max(a0, b0));
}

Vec3 readVec3Mm(const JsonReader& r, std::string_view key, double maxAbsMm)
{
    const Json& arr = r.array(key, 3);
    Vec3 v;
    for (std::size_t i = 0; i < 3; ++i) {
        const std::string field = r.fieldPath(key) + "[" + std::to_string(i) + "]";
        if (arr[i].is_null()) throw ConfigError(field, "is null (NaN?), expected a finite number");
        if (!arr[i].is_number()) throw ConfigError(field, "expected a number");
        const double x = arr[i].get<double>();
        if (!std::isfinite(x)) throw ConfigError(field, "is not finite, expected a finite number");
        if (std::abs(x) > maxAbsMm) {
            throw ConfigError(field, "value " + show(x) + " out of range [" + show(-maxAbsMm) + ", " + show(maxAbsMm) +
                                         "] mm");
        }
        v[static_cast<Eigen::Index>(i)] = x * 1e-3;
    }
    return v;
}

// Material keys shared by layers and the target; N/mm -> N/m, N/mm^2 -> N/m^2.
TissueMaterial readMaterial(const JsonReader& r)
{
    TissueMaterial m;
    m.k1 = r.number("k1_n_per_mm", 0, 1000) * 1e3;
    m.k2 = r.number("k2_n_per_mm2", 0, 1000) * 1e6;
    m.punctureForce = r.number("puncture_force_n", 0, 100);
    m.cuttingForce = r.number("cutting_force_n", 0, 100);
    m.friction = r.number("friction_n_per_mm", 0, 10) * 1e3;
    return m;
}

void validateMaterial(const TissueMaterial& m, const std::string& path, bool punctures)
{
    const auto fail = [&](const char* key, const std::string& reason) { throw ConfigError(path + "." + key, reason); };
    const auto check = [&](const char* key, double v, double scale, double maxShown) {
        if (!std::isfinite(v)) fail(key, "is not finite, expected a finite number");
        if (v < 0 || v / scale > maxShown) {
            fail(key, "value " + show(v / scale) + " out of range [0, " + show(maxShown) + "]");
        }
    };
    check("k1_n_per_mm", m.k1, 1e3, 1000);
    check("k2_n_per_mm2", m.k2, 1e6, 1000);
    check("puncture_force_n", m.punctureForce, 1, 100);
    check("cutting_force_n", m.cuttingForce, 1, 100);
    check("friction_n_per_mm", m.friction, 1e3, 10);
    if (punctures) {
        if (!(m.punctureForce > 0)) fail("puncture_force_n", "must be positive for a material that is punctured");
        if (!(m.k1 > 0 || m.k2 > 0)) {
            fail("k1_n_per_mm", "k1_n_per_mm and k2_n_per_mm2 are both 0: the stiffness force never reaches "
                                "puncture_force_n, so the material could never be punctured");
        }
    }
}

/// The boundaries along the current needle line (path positions from the entry point).
struct NeedleLine {
    std::array<double, kMaxTissueLayers + 1> top{}; ///< path position of layer k's top; top[n] = bottom
    bool targetOnPath = false;
    double targetIn = kFar, targetOut = kFar;
};

/// The step's input is finite and the axis has a direction (axisNorm: its norm).
bool validStep(const Vec3& entryPoint, const Vec3& axisIntoBody, double axisNorm, double depth, double velocity,
               double dt, bool hasApplied, double appliedForce)
{
    return entryPoint.allFinite() && axisIntoBody.allFinite() && axisNorm > 1e-9 && std::isfinite(depth) &&
           std::isfinite(velocity) && std::isfinite(dt) && dt >= 0 && (!hasApplied || std::isfinite(appliedForce));
}

/// The model's rupture state, by reference: which boundaries ruptured, and the record of it.
struct Ruptures {
    bool& surface;
    bool& target;
    std::array<PunctureEvent, kMaxTissueLayers + 1>& events;
    int& count;
};

/// The tip against the tissue.
struct TipContact {
    double materialDepth = 0; ///< m, the tip in the undeformed tissue
    double deflection = 0;    ///< m, of the boundary ahead of the tip
    int indenting = -1;       ///< that boundary: 0 (surface), kTargetBoundary, -1 none
    double stiffness = 0;     ///< N, the boundary's stiffness force
};

/// The first intact boundary at or beyond `from` (0: the surface, kTargetBoundary, -1: none) and
/// its path position `at`.
int nextIntactBoundary(const PhantomParams& params, const NeedleLine& path, double from, const Ruptures& r, double& at)
{
    const double surface = path.top[0];
    at = kFar;
    int id = -1;
    if (!r.surface && surface >= from - kEps && surface < kFar) {
        at = surface;
        id = 0;
    }
    if (params.hasTarget && path.targetOnPath && !r.target && path.targetIn >= from - kEps &&
        path.targetIn >= surface && path.targetIn < at) {
        at = path.targetIn;
        id = kTargetBoundary;
    }
    return id;
}

/// The tip moves with the needle unless it meets an intact boundary (the surface, the target),
/// which it then deflects ahead of itself until the stiffness force reaches the puncture force;
/// then the boundary ruptures and the tip jumps forward by the released deflection, possibly onto
/// the next intact boundary. `from`: the tip in the undeformed tissue at the last step.
TipContact pressOrRupture(const PhantomParams& params, const NeedleLine& path, double depth, double from, double time,
                          Ruptures& r)
{
    const TipContact free{depth, 0, -1, 0};
    for (int guard = 0; guard < kMaxTissueLayers + 2; ++guard) {
        double b = kFar;
        const int id = nextIntactBoundary(params, path, from, r, b);
        if (id < 0 || depth <= b) return free;
        const TissueMaterial& mat = id == kTargetBoundary ? params.target.material : params.layers[0].material;
        const double x = depth - b;
        const double stiffness = mat.stiffness(x);
        if (stiffness < mat.punctureForce) return {b, x, id, stiffness};
        // Rupture.
        if (r.count < static_cast<int>(r.events.size())) {
            r.events[static_cast<std::size_t>(r.count)] = {id, time, depth, x, stiffness};
        }
        ++r.count;
        (id == kTargetBoundary ? r.target : r.surface) = true;
        from = b + kEps;
    }
    return free;
}

struct TipRegion {
    TissueRegion region = TissueRegion::Outside;
    int layer = -1; ///< with TissueRegion::Layer
};

/// Which material the tip at `m` is in (a punctured target overrides the layer around it).
TipRegion regionOf(const NeedleLine& path, int n, double m, bool surfacePunctured, bool targetPunctured)
{
    if (!(m > path.top[0] + kEps && surfacePunctured)) return {};
    if (targetPunctured && path.targetOnPath && m > path.targetIn && m <= path.targetOut)
        return {TissueRegion::Target, -1};
    if (m > path.top[static_cast<std::size_t>(n)]) return {TissueRegion::BelowPhantom, -1};
    for (int k = 0; k < n; ++k) {
        if (m <= path.top[static_cast<std::size_t>(k + 1)]) return {TissueRegion::Layer, k};
    }
    return {TissueRegion::Layer, -1};
}

/// Every layer whose top the tip at `m` has passed has been entered.
void markEntered(const NeedleLine& path, int n, double m, std::array<bool, kMaxTissueLayers>& entered)
{
    for (int k = 0; k < n; ++k) {
        if (m > path.top[static_cast<std::size_t>(k)]) entered[static_cast<std::size_t>(k)] = true;
    }
}

/// The tip is loaded against the end of its cut by the tissue ahead of it, compressed as the
/// material's stiffness curve says for the cutting force. Backing off relaxes that tissue along
/// the same curve (the almond over 0.92 mm, the gelatin over 3.6 mm: its own stiffness, not a
/// stiffer one), coming back reloads it. `cutDepth`: the deepest material position cut so far.
double cuttingForce(const PhantomParams& params, const TipRegion& where, const TipContact& tip, double cutDepth)
{
    const TissueMaterial* material = where.region == TissueRegion::Target ? &params.target.material
                                     : where.region == TissueRegion::Layer
                                         ? &params.layers[static_cast<std::size_t>(where.layer)].material
                                         : nullptr;
    if (!material) return 0;
    const double m = tip.materialDepth;
    double cutting = material->tipLoadBackedOff(m > cutDepth + kEps ? 0.0 : cutDepth - m);
    // A tip that starts deflecting a boundary hands its cutting load over to the stiffness force
    // over the pre-sliding travel.
    if (tip.indenting >= 0) cutting *= std::max(0.0, 1.0 - tip.deflection / params.presliding);
    return cutting;
}

struct ShaftContact {
    double coulomb = 0; ///< N, the dynamic friction level of the length in contact
    double length = 0;  ///< m of needle inside tissue
};

/// The needle inside tissue, [surface, min(m, bottom)], layer by layer (a punctured target's
/// length with the target's friction).
ShaftContact shaftContact(const PhantomParams& params, const NeedleLine& path, int n, double m, bool surfacePunctured,
                          bool targetPunctured)
{
    ShaftContact c;
    const double surface = path.top[0];
    if (!surfacePunctured || !(m > surface)) return c;
    const double end = std::min(m, path.top[static_cast<std::size_t>(n)]);
    c.length = std::max(0.0, end - surface);
    double targetLen = 0;
    const bool targetInContact = targetPunctured && path.targetOnPath;
    for (int k = 0; k < n; ++k) {
        const double t0 = path.top[static_cast<std::size_t>(k)], t1 = path.top[static_cast<std::size_t>(k + 1)];
        double len = overlap(surface, end, t0, t1);
        if (targetInContact) {
            const double inside = overlap(std::max(surface, t0), std::min(end, t1), path.targetIn, path.targetOut);
            len -= inside;
            targetLen += inside;
        }
        c.coulomb += params.layers[static_cast<std::size_t>(k)].material.friction * len;
    }
    c.coulomb += params.target.material.friction * targetLen;
    return c;
}

/// The tissue sticks to the shaft and shears elastically (coulomb / presliding N/m) until the
/// friction reaches its cap: the dynamic level (+ viscous) in the direction of sliding, the static
/// limit otherwise. Inside the Karnopp band with a given load, static friction balances the rest
/// of it (`unbalanced`) up to its limit. `moved`: m since the last step; `previous`: its friction.
double shaftFriction(const PhantomParams& params, const ShaftContact& c, double velocity, double moved, double previous,
                     bool hasApplied, double unbalanced)
{
    if (!(c.length > 0)) return 0;
    const double halfBand = 0.5 * params.karnoppDv;
    const double limit = params.staticFrictionFactor * c.coulomb;
    const double elastic = previous + c.coulomb / params.presliding * moved;
    if (velocity > halfBand) return std::clamp(elastic, -limit, c.coulomb + params.viscous * velocity);
    if (velocity < -halfBand) return std::clamp(elastic, -c.coulomb + params.viscous * velocity, limit);
    if (hasApplied) return std::clamp(unbalanced, -limit, limit);
    return std::clamp(elastic, -limit, limit); // at rest: holds what it was loaded with
}

} // namespace

double TissueMaterial::punctureDeflection() const
{
    return deflectionAt(punctureForce);
}

double TissueMaterial::deflectionAt(double force) const
{
    if (k2 > 0) return (-k1 + std::sqrt(k1 * k1 + 4 * k2 * force)) / (2 * k2);
    return k1 > 0 ? force / k1 : kFar;
}

double TissueMaterial::tipLoadBackedOff(double backed) const
{
    if (backed <= 0) return cuttingForce;
    const double compressed = deflectionAt(cuttingForce);
    if (!(compressed < kFar)) return 0; // no stiffness: nothing holds the load once the tip leaves
    return backed >= compressed ? 0.0 : std::min(cuttingForce, stiffness(compressed - backed));
}

// ---------------------------------------------------------------------------------------------
// Parameters

PhantomParams PhantomParams::defaults()
{
    PhantomParams p;
    p.entryPoint = Vec3::Zero();
    p.noiseRms = 0.005;
    p.bias = 0.02;
    p.layerCount = 2;
    p.layers[0] = {"skin", 0.0015, {0.15e3, 0.02e6, 1.6, 0.35, 0.010e3}};
    p.layers[1] = {"gelatin", 0.060, {0.04e3, 0.002e6, 0.45, 0.18, 0.006e3}};
    p.hasTarget = true;
    p.target = {"almond", Vec3(0, 0, -0.040), Vec3(0.011, 0.007, 0.0045), {0.9e3, 0.1e6, 3.0, 0.9, 0.02e3}};
    p.karnoppDv = 0.5e-3;
    p.viscous = 0.002e3;
    p.staticFrictionFactor = 1.2;
    p.presliding = 0.1e-3;
    p.features = PhantomFeatures::defaults();
    return p;
}

PhantomParams PhantomParams::fromJson(const JsonReader& phantom)
{
    PhantomParams p;
    allowOnlyKeys(phantom,
                  {"entry_point_mm", "noise_rms_n", "bias_n", "layers", "target", "karnopp_dv_mm_per_s",
                   "viscous_n_s_per_mm", "static_friction_factor", "presliding_mm", "size_mm", "beads", "vessel"});
    p.entryPoint = readVec3Mm(phantom, "entry_point_mm", 1000);
    p.noiseRms = phantom.number("noise_rms_n", 0, 10);
    p.bias = phantom.number("bias_n", -100, 100);
    const Json& layers = phantom.array("layers");
    if (layers.empty() || layers.size() > static_cast<std::size_t>(kMaxTissueLayers)) {
        phantom.fail("layers", "expected 1 to " + std::to_string(kMaxTissueLayers) + " layers, found " +
                                   std::to_string(layers.size()));
    }
    p.layerCount = static_cast<int>(layers.size());
    for (std::size_t i = 0; i < layers.size(); ++i) {
        const JsonReader l = phantom.element("layers", i);
        allowOnlyKeys(l, {"name", "thickness_mm", "k1_n_per_mm", "k2_n_per_mm2", "puncture_force_n", "cutting_force_n",
                          "friction_n_per_mm"});
        TissueLayerParams& layer = p.layers[i];
        layer.name = l.string("name");
        layer.thickness = l.lengthMm("thickness_mm", 0, 1000);
        layer.material = readMaterial(l);
    }
    p.hasTarget = phantom.has("target") && !phantom.json().at("target").is_null();
    if (p.hasTarget) {
        const JsonReader t = phantom.object("target");
        allowOnlyKeys(t, {"name", "centre_mm", "semi_axes_mm", "k1_n_per_mm", "k2_n_per_mm2", "puncture_force_n",
                          "cutting_force_n", "friction_n_per_mm"});
        p.target.name = t.string("name");
        p.target.centre = readVec3Mm(t, "centre_mm", 1000);
        p.target.semiAxes = readVec3Mm(t, "semi_axes_mm", 1000);
        p.target.material = readMaterial(t);
    }
    p.karnoppDv = phantom.number("karnopp_dv_mm_per_s", 0, 1000) * 1e-3;
    p.viscous = phantom.number("viscous_n_s_per_mm", 0, 10) * 1e3;
    p.staticFrictionFactor = phantom.number("static_friction_factor", 0, 100);
    p.presliding = phantom.numberOr("presliding_mm", p.presliding * 1e3, 0, 10) * 1e-3;
    p.features = PhantomFeatures::fromJson(phantom);
    p.validate(phantom.path());
    return p;
}

double PhantomParams::totalThickness() const
{
    double t = 0;
    for (int i = 0; i < layerCount; ++i)
        t += layers[static_cast<std::size_t>(i)].thickness;
    return t;
}

void PhantomParams::validate(const std::string& path) const
{
    const auto field = [&](const std::string& key) { return path.empty() ? key : path + "." + key; };
    if (!entryPoint.allFinite()) throw ConfigError(field("entry_point_mm"), "is not finite");
    if (!std::isfinite(noiseRms) || noiseRms < 0) {
        throw ConfigError(field("noise_rms_n"), "value " + show(noiseRms) + " must be a finite number >= 0");
    }
    if (!std::isfinite(bias)) throw ConfigError(field("bias_n"), "is not finite, expected a finite number");
    if (layerCount < 1 || layerCount > kMaxTissueLayers) {
        throw ConfigError(field("layers"), "expected 1 to " + std::to_string(kMaxTissueLayers) + " layers, found " +
                                               std::to_string(layerCount));
    }
    for (int i = 0; i < layerCount; ++i) {
        const TissueLayerParams& l = layers[static_cast<std::size_t>(i)];
        const std::string lp = field("layers[" + std::to_string(i) + "]");
        if (l.name.empty()) throw ConfigError(lp + ".name", "must not be empty");
        if (!std::isfinite(l.thickness) || l.thickness <= 0) {
            throw ConfigError(lp + ".thickness_mm", "value " + show(l.thickness * 1e3) + " mm must be positive");
        }
        // Only the outermost layer is punctured; inner layers are cut straight on.
        validateMaterial(l.material, lp, i == 0);
    }
    if (hasTarget) {
        const std::string tp = field("target");
        if (target.name.empty()) throw ConfigError(tp + ".name", "must not be empty");
        if (!target.centre.allFinite()) throw ConfigError(tp + ".centre_mm", "is not finite");
        if (!target.semiAxes.allFinite() || (target.semiAxes.array() <= 0).any()) {
            throw ConfigError(tp + ".semi_axes_mm", "every semi-axis must be a positive finite length");
        }
        validateMaterial(target.material, tp, true);
        const double below = entryPoint.z() - target.centre.z();
        if (!(below > 0 && below < totalThickness())) {
            throw ConfigError(tp + ".centre_mm", "the centre is " + show(below * 1e3) +
                                                     " mm below the surface (entry_point_mm); it must lie inside "
                                                     "the phantom, between 0 and " +
                                                     show(totalThickness() * 1e3) + " mm below it");
        }
    }
    if (!std::isfinite(karnoppDv) || karnoppDv <= 0) {
        throw ConfigError(field("karnopp_dv_mm_per_s"),
                          "value " + show(karnoppDv * 1e3) + " must be positive (width of the zero-velocity band)");
    }
    if (!std::isfinite(viscous) || viscous < 0) {
        throw ConfigError(field("viscous_n_s_per_mm"), "value " + show(viscous * 1e-3) + " must be >= 0");
    }
    if (!std::isfinite(presliding) || presliding <= 0) {
        throw ConfigError(field("presliding_mm"),
                          "value " + show(presliding * 1e3) + " must be positive (the tissue's pre-sliding travel)");
    }
    if (!std::isfinite(staticFrictionFactor) || staticFrictionFactor < 1) {
        throw ConfigError(field("static_friction_factor"),
                          "value " + show(staticFrictionFactor) +
                              " must be at least 1 (static friction is not below dynamic friction)");
    }
    validatePhantomFeatures(*this, path);
}

// ---------------------------------------------------------------------------------------------
// Model

const char* toString(TissueRegion r)
{
    switch (r) {
    case TissueRegion::Outside: return "outside";
    case TissueRegion::Layer: return "layer";
    case TissueRegion::Target: return "target";
    case TissueRegion::BelowPhantom: return "below-phantom";
    }
    return "unknown";
}

struct TissueModel::Path : NeedleLine {};

TissueModel::TissueModel(const PhantomParams& params) : params_(params)
{
    reset();
}

void TissueModel::reset()
{
    info_ = TissueLayerInfo{};
    time_ = 0;
    materialDepth_ = std::numeric_limits<double>::lowest();
    cutDepth_ = std::numeric_limits<double>::lowest();
    surfacePunctured_ = false;
    targetPunctured_ = false;
    entered_.fill(false);
    lastForce_ = 0;
    friction_ = 0;
    lastDepth_ = 0;
    haveDepth_ = false;
    punctures_.fill(PunctureEvent{});
    punctureCount_ = 0;
}

TissueModel::Path TissueModel::pathFor(const Vec3& entry, const Vec3& axis) const
{
    Path path;
    // Layers are slabs below the surface plane z = entryPoint.z: a depth h below it is met at
    // path position (entry.z - surface.z + h) / cos, cos = how much the axis points into the body.
    const double cosine = -axis.z();
    const double above = entry.z() - params_.entryPoint.z();
    double h = 0;
    for (int k = 0; k <= params_.layerCount; ++k) {
        path.top[static_cast<std::size_t>(k)] = cosine > kMinCosine ? (above + h) / cosine : kFar;
        if (k < params_.layerCount) h += params_.layers[static_cast<std::size_t>(k)].thickness;
    }
    if (params_.hasTarget) {
        // |(entry + s axis - c) / e|^2 = 1, a quadratic in s.
        const Vec3 e = params_.target.semiAxes;
        const Vec3 p = (entry - params_.target.centre).cwiseQuotient(e);
        const Vec3 u = axis.cwiseQuotient(e);
        const double a = u.squaredNorm(), b = 2 * p.dot(u), c = p.squaredNorm() - 1;
        const double disc = b * b - 4 * a * c;
        if (disc > 0) {
            const double r = std::sqrt(disc);
            path.targetIn = (-b - r) / (2 * a);
            path.targetOut = (-b + r) / (2 * a);
            path.targetOnPath = path.targetOut > 0;
        }
    }
    return path;
}

double TissueModel::step(const Vec3& entryPoint, const Vec3& axisIntoBody, double depth, double velocity, double dt)
{
    return advance(entryPoint, axisIntoBody, depth, velocity, dt, false, 0);
}

double TissueModel::stepWithAppliedForce(const Vec3& entryPoint, const Vec3& axisIntoBody, double depth,
                                         double velocity, double dt, double appliedForce)
{
    return advance(entryPoint, axisIntoBody, depth, velocity, dt, true, appliedForce);
}

double TissueModel::advance(const Vec3& entryPoint, const Vec3& axisIntoBody, double depth, double velocity, double dt,
                            bool hasApplied, double appliedForce)
{
    const double axisNorm = axisIntoBody.norm();
    if (!validStep(entryPoint, axisIntoBody, axisNorm, depth, velocity, dt, hasApplied, appliedForce)) {
        info_.validInput = false;
        return lastForce_;
    }
    const Vec3 axis = axisIntoBody / axisNorm;
    time_ += dt;
    const Path path = pathFor(entryPoint, axis);
    const int n = params_.layerCount;

    // 1. Where is the tip in the undeformed tissue (boundaries deflected or ruptured)?
    Ruptures ruptures{surfacePunctured_, targetPunctured_, punctures_, punctureCount_};
    const TipContact tip = pressOrRupture(params_, path, depth, materialDepth_, time_, ruptures);
    const double m = tip.materialDepth;

    // 2. Which material is the tip in?
    const TipRegion where = regionOf(path, n, m, surfacePunctured_, targetPunctured_);
    if (where.region != TissueRegion::Outside) markEntered(path, n, m, entered_);

    // 3. Cutting: only while the tip advances into material not cut before.
    const double cutting = cuttingForce(params_, where, tip, cutDepth_);
    if (where.region != TissueRegion::Outside) cutDepth_ = std::max(cutDepth_, m);

    // 4. Friction along the needle inside tissue.
    const ShaftContact shaft = shaftContact(params_, path, n, m, surfacePunctured_, targetPunctured_);
    const double moved = haveDepth_ ? depth - lastDepth_ : 0.0;
    const double friction =
        shaftFriction(params_, shaft, velocity, moved, friction_, hasApplied, appliedForce - tip.stiffness - cutting);
    friction_ = friction;
    lastDepth_ = depth;
    haveDepth_ = true;

    const double total = tip.stiffness + cutting + friction;
    materialDepth_ = m;
    lastForce_ = total;

    info_.region = where.region;
    info_.layer = where.layer;
    info_.indenting = tip.indenting;
    info_.deflection = tip.deflection;
    info_.depth = depth;
    info_.materialDepth = m;
    info_.contactLength = shaft.length;
    info_.stiffnessForce = tip.stiffness;
    info_.cuttingForce = cutting;
    info_.frictionForce = friction;
    info_.totalForce = total;
    info_.staticFriction = std::abs(velocity) <= 0.5 * params_.karnoppDv && shaft.length > 0;
    info_.layerPunctured = entered_;
    info_.targetPunctured = targetPunctured_;
    info_.targetOnPath = path.targetOnPath;
    info_.targetEntryDepth = path.targetOnPath ? path.targetIn : 0;
    info_.targetExitDepth = path.targetOnPath ? path.targetOut : 0;
    info_.tip = entryPoint + depth * axis;
    info_.punctureCount = punctureCount_;
    info_.validInput = true;
    return total;
}

// ---------------------------------------------------------------------------------------------
// Noise

double GaussianNoise::uniform()
{
    state_ += 0x9E3779B97F4A7C15ull; // splitmix64
    std::uint64_t z = state_;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    z ^= z >> 31;
    return (static_cast<double>(z >> 11) + 1.0) * 0x1.0p-53;
}

double GaussianNoise::next()
{
    if (hasSpare_) {
        hasSpare_ = false;
        return rms_ * spare_;
    }
    const double r = std::sqrt(-2.0 * std::log(uniform()));
    const double a = 2.0 * kPi * uniform();
    spare_ = r * std::sin(a);
    hasSpare_ = true;
    return rms_ * r * std::cos(a);
}

} // namespace ns::sim
