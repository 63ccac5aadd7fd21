#pragma once
// The simulated phantom (TISSUE_MODEL.md): skin over gelatin with an ellipsoidal almond target,
// and the axial force on a stiff straight needle that enters it through a fixed entry point.
// Okamura et al. (IEEE TBME 51(10), 2004): stiffness before puncture, cutting and Karnopp
// friction after. Pure physics in SI units, no CAN; sensor noise and bias belong to the force
// sensor simulation (GaussianNoise below is its deterministic generator).
#include "core/config/json_reader.hpp"
#include "core/kinematics/rotations.hpp"
#include "hardware/sim/phantom_features.hpp"

#include <array>
#include <cstdint>
#include <string>

namespace ns::sim {

constexpr int kMaxTissueLayers = 4;
/// Index of the target in boundary ids (layers are 0..kMaxTissueLayers-1).
constexpr int kTargetBoundary = kMaxTissueLayers;

/// Mechanical constants of one material, SI.
struct TissueMaterial {
    double k1 = 0;            ///< N/m, linear stiffness of the deflection before puncture
    double k2 = 0;            ///< N/m^2, quadratic stiffness
    double punctureForce = 0; ///< N, the stiffness force at which the material ruptures
    double cuttingForce = 0;  ///< N, while the tip advances through the punctured material
    double friction = 0;      ///< N/m of needle length in contact (dynamic Coulomb level)

    /// Stiffness force at deflection x (m): k1 x + k2 x^2.
    double stiffness(double x) const { return k1 * x + k2 * x * x; }
    /// Deflection (m) at which the stiffness force reaches the puncture force.
    double punctureDeflection() const;
    /// Deflection (m) at which the stiffness force equals `force` (the inverse of stiffness()).
    double deflectionAt(double force) const;
    /// The cutting load at the tip after it backed off the end of its cut by `backed` (m): the
    /// load rests on the tissue ahead of the tip, compressed by deflectionAt(cuttingForce); it
    /// relaxes along the material's own stiffness curve, stiffness(deflectionAt(Fc) - backed).
    double tipLoadBackedOff(double backed) const;
};

struct TissueLayerParams {
    std::string name;
    double thickness = 0; ///< m, measured along the surface normal
    TissueMaterial material{};
};

struct TissueTargetParams {
    std::string name;
    Vec3 centre = Vec3::Zero();   ///< m, base frame
    Vec3 semiAxes = Vec3::Zero(); ///< m, along the base frame's x, y, z
    TissueMaterial material{};
};

/// The phantom. The surface is the plane through entryPoint with normal +z (out of the body, the
/// slave's z); layers are slabs below it in order; the target is an axis-aligned ellipsoid.
/// Only the outermost layer and the target have a puncture phase: under the skin the tip cuts
/// straight on into the gelatin (a bare phantom is one whose first layer is the gelatin).
struct PhantomParams {
    Vec3 entryPoint = Vec3::Zero(); ///< m, a point of the phantom surface (default the RCM)
    double noiseRms = 0;            ///< N, force sensor noise (used by the sensor simulation)
    double bias = 0;                ///< N, force sensor bias (used by the sensor simulation)
    std::array<TissueLayerParams, kMaxTissueLayers> layers{};
    int layerCount = 0;
    bool hasTarget = false;
    TissueTargetParams target{};
    double karnoppDv = 0;            ///< m/s, width of the Karnopp zero-velocity band
    double viscous = 0;              ///< N s/m, viscous friction while in contact and sliding
    double staticFrictionFactor = 1; ///< static limit = factor * dynamic Coulomb level (>= 1)
    /// m, pre-sliding displacement: the tissue sticks to the shaft and to the tip and shears
    /// elastically over this travel before it slips, so the friction reverses and the cutting
    /// load at the tip unloads over a displacement, not in one step (TISSUE_MODEL.md's Karnopp
    /// band alone switches them on the sign of the velocity: a 1 um reversal of a position-
    /// controlled drive flipped the force by 2 x friction + cutting within 1 ms).
    double presliding = 0.1e-3;
    /// For the phantom's images: lateral size, fiducial beads, the vessel beside the target path
    /// (phantom_features.hpp; the force model does not use them).
    PhantomFeatures features{};

    /// The defaults of TISSUE_MODEL.md (the values resources/config/default-rig.json ships).
    static PhantomParams defaults();
    /// Reads the "phantom" section (mm, N/mm, ... as the keys say); throws ConfigError naming the
    /// field. The "target" object is optional (absent: no target).
    static PhantomParams fromJson(const JsonReader& phantom);
    /// Ranges and consistency (puncture reachable, static >= dynamic, target inside the phantom,
    /// beads and vessel inside the phantom and off the target path).
    void validate(const std::string& path = "phantom") const;
    /// m, sum of the layer thicknesses.
    double totalThickness() const;
};

enum class TissueRegion : std::uint8_t {
    Outside,     ///< the tip has not entered the phantom (it may be deflecting the surface)
    Layer,       ///< in layer `TissueLayerInfo::layer`
    Target,      ///< inside the (punctured) target
    BelowPhantom ///< past the last layer
};
const char* toString(TissueRegion r);

/// What the last step() found. Depths are path lengths along the needle from the entry point.
struct TissueLayerInfo {
    TissueRegion region = TissueRegion::Outside; ///< where the tip is in the undeformed tissue
    int layer = -1;                              ///< with Region::Layer: the layer index
    int indenting = -1;       ///< boundary being deflected ahead of the tip: 0 (surface), kTargetBoundary, -1 none
    double deflection = 0;    ///< m, of that boundary
    double depth = 0;         ///< m, the needle depth given to step()
    double materialDepth = 0; ///< m, tip position in the undeformed tissue (depth - deflection)
    double contactLength = 0; ///< m of needle inside tissue
    double stiffnessForce = 0, cuttingForce = 0, frictionForce = 0, totalForce = 0; ///< N
    bool staticFriction = false;                         ///< velocity inside the Karnopp band
    std::array<bool, kMaxTissueLayers> layerPunctured{}; ///< the needle has entered layer k
    bool targetPunctured = false;
    bool targetOnPath = false;   ///< the needle's line meets the target
    double targetEntryDepth = 0; ///< m, where the line enters the target (with targetOnPath)
    double targetExitDepth = 0;  ///< m
    Vec3 tip = Vec3::Zero();     ///< m, entry + depth * axis
    int punctureCount = 0;
    bool validInput = true; ///< false when the last step() got non-finite input (state kept)
};

/// A rupture: the boundary (0 = surface layer, kTargetBoundary = target), when and where.
struct PunctureEvent {
    int boundary = -1;
    double time = 0;       ///< s, sum of the dt given to step() since reset()
    double depth = 0;      ///< m, needle depth at the rupture
    double deflection = 0; ///< m, released deflection (the tip jumps forward by it)
    double force = 0;      ///< N, stiffness force at the rupture
};

/// The axial force on the needle, stepped at the simulation rate. State: which boundaries have
/// ruptured, the deflection of the one the tip is pushing, the tip's place in the undeformed
/// tissue and the depth cut so far (re-advancing in an existing channel does not cut again).
/// Modelling choices beyond TISSUE_MODEL.md: while the tip deflects the almond it cuts no gelatin
/// (the force dips by the gelatin's cutting force at contact, then rises); boundaries are found
/// along the current needle line every step, so steering moves them, and an intact target that a
/// pivot sweeps the tip into is treated as pushed aside; lateral forces are not modelled.
class TissueModel {
public:
    explicit TissueModel(const PhantomParams& params = PhantomParams::defaults());

    const PhantomParams& params() const { return params_; }
    /// Intact phantom, needle outside.
    void reset();

    /// Advances the model to the needle's new state; call every simulation step (no allocation).
    /// entryPoint: where the needle passes the RCM (m, base frame; fixed while inserted);
    /// axisIntoBody: needle direction into the body (normalised here; the slave's -R z);
    /// depth: tip past the entry point along the axis (m); velocity: d(depth)/dt (m/s);
    /// dt: s. Returns the axial force on the needle (N, positive resisting insertion).
    /// Friction is elastic over the pre-sliding displacement (it changes by coulomb / presliding
    /// per metre of travel) and capped by the dynamic level (+ viscous) while sliding, by the
    /// static limit inside the Karnopp band: at rest it holds what the needle was last loaded with.
    /// The cutting load at the tip unloads linearly over the pre-sliding displacement when the
    /// tip backs off the end of its cut, and reloads when it returns. Non-finite input leaves the state unchanged and
    /// returns the last force.
    double step(const Vec3& entryPoint, const Vec3& axisIntoBody, double depth, double velocity, double dt);
    /// As step(), with the axial force the drive applies (N, positive pushing into the body):
    /// inside the zero-velocity band static friction balances it up to its limit.
    double stepWithAppliedForce(const Vec3& entryPoint, const Vec3& axisIntoBody, double depth, double velocity,
                                double dt, double appliedForce);

    TissueLayerInfo current() const { return info_; }
    int punctureCount() const { return punctureCount_; }
    /// Puncture i (0 <= i < punctureCount()).
    const PunctureEvent& puncture(int i) const { return punctures_[static_cast<std::size_t>(i)]; }

private:
    struct Path; // boundaries along the current needle line
    double advance(const Vec3& entryPoint, const Vec3& axisIntoBody, double depth, double velocity, double dt,
                   bool hasApplied, double appliedForce);
    Path pathFor(const Vec3& entryPoint, const Vec3& axis) const;

    PhantomParams params_;
    TissueLayerInfo info_{};
    double time_ = 0;
    double materialDepth_ = 0; ///< tip in the undeformed tissue at the last step
    double cutDepth_ = 0;      ///< deepest material position reached (cut) so far
    bool surfacePunctured_ = false;
    bool targetPunctured_ = false;
    std::array<bool, kMaxTissueLayers> entered_{};
    double lastForce_ = 0;
    double friction_ = 0;  ///< N, friction state (elastic pre-sliding, capped by Coulomb / static limit)
    double lastDepth_ = 0; ///< m, depth at the last step (for the pre-sliding displacement)
    bool haveDepth_ = false;
    std::array<PunctureEvent, kMaxTissueLayers + 1> punctures_{};
    int punctureCount_ = 0;
};

/// Deterministic Gaussian noise (splitmix64 + Box-Muller), for sensor simulations; no allocation.
struct GaussianNoise {
    explicit GaussianNoise(double rms = 0, std::uint64_t seed = 0x5eed) : rms_(rms), state_(seed) {}
    /// Next sample, N(0, rms^2).
    double next();
    double rms() const { return rms_; }

private:
    double uniform(); ///< (0, 1]
    double rms_;
    std::uint64_t state_;
    double spare_ = 0;
    bool hasSpare_ = false;
};

} // namespace ns::sim
