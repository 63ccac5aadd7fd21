#include "core/kinematics/master_kinematics.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <limits>

namespace ns {
namespace {

// |det[S1, S2, S3]| = s12 s23 |sin psi2| below this (absolute) is treated as a chain singularity:
// the row weight 1/det is clamped in the iteration and the final pose is reported NearSingular.
constexpr double kMinChainDet = 0.02;
// Largest rotation (rad) of one Newton / Gauss-Newton step: keeps cold starts from jumping branches.
constexpr double kMaxStep = 0.5;
// Continuation (cold-start fallback): step in the joint-path parameter and its limits.
constexpr double kContinuationFirstStep = 1.0 / 8.0;
constexpr double kContinuationMaxStep = 1.0 / 4.0;
constexpr double kContinuationMinStep = 1.0 / 1024.0;
constexpr double kContinuationTolerance = 1e-8;
constexpr int kContinuationStepIterations = 10;
constexpr int kContinuationIterationBudget = 600;
// A cold start from home is accepted at once only with a residual this small (rad); otherwise the
// continuations run too and the lower residual wins.
constexpr double kColdAcceptResidual = 1e-9;
// A warm start whose answer lies farther than this (rad, any Euler angle) from the prediction has
// jumped: at 1 kHz and 30 deg/s a tracked pose moves 5e-4 rad per cycle.
constexpr double kTrackingJump = 0.02;
// Below this |cos mu2| the Euler-rate matrix E(mu) is singular (gimbal lock of the x-y-z angles).
constexpr double kMinCosMu2 = 1e-9;

struct Trig {
    double s1, c1, s2, c2, s3, c3;
};

inline Trig trigOf(const Vec3& mu)
{
    return {std::sin(mu[0]), std::cos(mu[0]), std::sin(mu[1]), std::cos(mu[1]), std::sin(mu[2]), std::cos(mu[2])};
}

/// sin and cos of a + d from those of a, for a small step d (series to d^6: exact in double for
/// |d| < 1e-3); larger steps call the library. Saves the trigonometry of Newton's later iterations.
inline void addAngle(double& s, double& c, double d)
{
    const double d2 = d * d;
    const double sd = d * (1 - d2 / 6 * (1 - d2 / 20));
    const double cd = 1 - d2 / 2 * (1 - d2 / 12 * (1 - d2 / 30));
    const double s0 = s;
    s = s0 * cd + c * sd;
    c = c * cd - s0 * sd;
}

inline Trig advance(const Trig& t, const Vec3& mu, const Vec3& step)
{
    constexpr double kSeriesLimit = 1e-3;
    if (step.cwiseAbs().maxCoeff() >= kSeriesLimit) return trigOf(mu);
    Trig n = t;
    addAngle(n.s1, n.c1, step[0]);
    addAngle(n.s2, n.c2, step[1]);
    addAngle(n.s3, n.c3, step[2]);
    return n;
}

/// Rx(mu1) Ry(mu2) Rz(mu3) written out.
inline Mat3 rotationOf(const Trig& t)
{
    Mat3 r;
    r << t.c2 * t.c3, -t.c2 * t.s3, t.s2,                                                  //
        t.s1 * t.s2 * t.c3 + t.c1 * t.s3, -t.s1 * t.s2 * t.s3 + t.c1 * t.c3, -t.s1 * t.c2, //
        -t.c1 * t.s2 * t.c3 + t.s1 * t.s3, t.c1 * t.s2 * t.s3 + t.s1 * t.c3, t.c1 * t.c2;
    return r;
}

/// d(mu)/dt from the base-frame angular velocity: the inverse of E(mu) written out.
inline Vec3 eulerRateFromOmega(const Trig& t, const Vec3& w)
{
    const double mu3 = (t.c1 * w.z() - t.s1 * w.y()) / t.c2;
    const double mu2 = t.c1 * w.y() + t.s1 * w.z();
    return {w.x() - t.s2 * mu3, mu2, mu3};
}

/// Per-chain vectors that depend on phi only: S_2 and S_1 x S_2 in the base frame.
struct ChainSetup {
    Vec3 s2;
    Vec3 s1xs2;
};
using Setup = std::array<ChainSetup, 4>;

inline Setup makeSetup(const MasterConstants& k, const Vec4& phi)
{
    Setup s;
    for (int m = 0; m < 4; ++m) {
        const MasterChainConstants& c = k.chains[static_cast<std::size_t>(m)];
        // psi1 = phi1 + 90 deg: sin psi1 = cos phi1, cos psi1 = -sin phi1.
        const double cp = std::cos(phi[m]), sp = std::sin(phi[m]);
        const Vec3 radial = cp * c.b1 + sp * c.b2; // R0b (sin psi1, -cos psi1, 0)
        s[static_cast<std::size_t>(m)].s2 = c.s12 * radial + c.c12 * c.b3;
        s[static_cast<std::size_t>(m)].s1xs2 = c.s12 * (cp * c.b2 - sp * c.b1);
    }
    return s;
}

/// Everything one evaluation at mu yields.
struct Evaluation {
    Vec4 e = Vec4::Zero();      ///< joint-equivalent constraint error g_m / det_m (rad)
    Vec4 det = Vec4::Zero();    ///< det[S1, S2, S3] = s12 s23 sin psi2 (unclamped)
    Vec4 weight = Vec4::Ones(); ///< 1 / det, with |det| clamped to kMinChainDet
    Mat43 jac = Mat43::Zero();  ///< rows (S2 x S3)^T / det: the mechanism Jacobian (omega -> phiDot)
    bool regular = true;        ///< every |det| >= kMinChainDet
};

inline void evaluate(const MasterConstants& k, const Setup& setup, const Mat3& r, Evaluation& ev)
{
    ev.regular = true;
    for (int m = 0; m < 4; ++m) {
        const MasterChainConstants& c = k.chains[static_cast<std::size_t>(m)];
        const ChainSetup& s = setup[static_cast<std::size_t>(m)];
        const Vec3 s3 = r * c.v;
        const double g = s.s2.dot(s3) - c.c23;
        const double det = s.s1xs2.dot(s3);
        ev.det[m] = det;
        double w = det;
        if (std::abs(det) < kMinChainDet) {
            ev.regular = false;
            w = det < 0 ? -kMinChainDet : kMinChainDet;
        }
        const double inv = 1.0 / w;
        ev.weight[m] = inv;
        ev.e[m] = g * inv;
        ev.jac.row(m) = s.s2.cross(s3).transpose() * inv;
    }
}

/// Inverse of the symmetric 3x3 n by the adjugate; false when n is numerically singular.
inline bool invertSymmetric3(const Mat3& n, Mat3& inv)
{
    const double a00 = n(1, 1) * n(2, 2) - n(1, 2) * n(1, 2);
    const double a01 = n(0, 2) * n(1, 2) - n(0, 1) * n(2, 2);
    const double a02 = n(0, 1) * n(1, 2) - n(0, 2) * n(1, 1);
    const double a11 = n(0, 0) * n(2, 2) - n(0, 2) * n(0, 2);
    const double a12 = n(0, 1) * n(0, 2) - n(0, 0) * n(1, 2);
    const double a22 = n(0, 0) * n(1, 1) - n(0, 1) * n(0, 1);
    const double det = n(0, 0) * a00 + n(0, 1) * a01 + n(0, 2) * a02;
    const double scale = n.trace() / 3.0;
    if (!(std::abs(det) > 1e-18 * scale * scale * scale) || !std::isfinite(det)) return false;
    const double f = 1.0 / det;
    inv << a00 * f, a01 * f, a02 * f, a01 * f, a11 * f, a12 * f, a02 * f, a12 * f, a22 * f;
    return true;
}

using Mat34 = Eigen::Matrix<double, 3, 4>;

/// Which chains a solve uses: all four (Gauss-Newton) or the three other than `skip` (square Newton).
constexpr int kAllChains = -1;

inline void rowsWithout(const Mat43& j, int skip, Vec3& a, Vec3& b, Vec3& c)
{
    const int i0 = skip == 0 ? 1 : 0;
    const int i1 = skip <= 1 ? 2 : 1;
    const int i2 = skip <= 2 ? 3 : 2;
    a = j.row(i0).transpose();
    b = j.row(i1).transpose();
    c = j.row(i2).transpose();
}

/// The solve's left inverse P (omega = P e): (J^T J)^-1 J^T on four chains, or the inverse of the
/// three used rows (the skipped chain's column zero). False when the system is singular.
inline bool leftInverse(const Mat43& j, int skip, Mat34& p, Mat3& normal)
{
    if (skip == kAllChains) {
        Mat3 ninv;
        normal.noalias() = j.transpose() * j;
        if (!invertSymmetric3(normal, ninv)) return false;
        p.noalias() = ninv * j.transpose();
        return true;
    }
    Vec3 a, b, c;
    rowsWithout(j, skip, a, b, c);
    const Vec3 bc = b.cross(c), ca = c.cross(a), ab = a.cross(b);
    const double det = a.dot(bc);
    if (!(std::abs(det) > 1e-9 * a.norm() * b.norm() * c.norm()) || !std::isfinite(det)) return false;
    const double f = 1.0 / det;
    const int i0 = skip == 0 ? 1 : 0;
    const int i1 = skip <= 1 ? 2 : 1;
    const int i2 = skip <= 2 ? 3 : 2;
    p.col(i0) = bc * f;
    p.col(i1) = ca * f;
    p.col(i2) = ab * f;
    p.col(skip).setZero();
    return true;
}

/// Only the joint-equivalent errors e_m = g_m / det_m at R, with the row weights of an earlier full
/// evaluation (a chord step: for the tiny steps it is used on, the weights change by ~ the step).
inline Vec4 errorsOnly(const MasterConstants& k, const Setup& setup, const Mat3& r, const Vec4& weight)
{
    Vec4 e;
    for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        e[m] = (setup[i].s2.dot(r * k.chains[i].v) - k.chains[i].c23) * weight[m];
    }
    return e;
}

struct Solve {
    Vec3 mu = Vec3::Zero();
    Vec4 residual = Vec4::Zero(); ///< e after the last step (linearised update, exact to 2nd order)
    Evaluation ev;                ///< the last full evaluation (within a step of mu)
    Mat3 normal = Mat3::Zero();   ///< J^T J of that evaluation (four chains only)
    int iterations = 0;
    bool converged = false;
    bool solvable = true; ///< the linear systems were regular and mu stayed off gimbal lock
    bool branchOk = false;
};

/// Newton (three chains) or Gauss-Newton (four chains) from mu on the joint-weighted constraints.
/// Once the steps are small (< 1e-6 rad), iterations keep the last Jacobian (chord steps): their
/// contraction factor is about the last step, so they converge as fast as full ones at half the cost.
inline Solve iterate(const MasterConstants& k, const Setup& setup, const Vec3& start, int skip, double tolerance,
                     int maxIterations)
{
    constexpr double kChordStep = 1e-6;
    Solve s;
    s.mu = start;
    Vec3 step = Vec3::Zero();
    Trig t = trigOf(s.mu);
    Mat34 p;
    bool chordReady = false;
    double lastStep = kPi;
    for (int it = 0; it < maxIterations; ++it) {
        if (it > 0) t = advance(t, s.mu, step);
        if (std::abs(t.c2) < kMinCosMu2) {
            s.solvable = false;
            break;
        }
        const Mat3 r = rotationOf(t);
        Vec4 e;
        Vec3 omega;
        bool full = !(chordReady && lastStep < kChordStep);
        if (!full) {
            e = errorsOnly(k, setup, r, s.ev.weight);
            omega.noalias() = p * e;
            // Not contracting fast (far from quadratic convergence): take a full step instead.
            if (omega.cwiseAbs().maxCoeff() > 0.25 * lastStep) full = true;
        }
        if (full) {
            evaluate(k, setup, r, s.ev);
            if (!leftInverse(s.ev.jac, skip, p, s.normal)) {
                s.solvable = false;
                break;
            }
            e = s.ev.e;
            omega.noalias() = p * e;
            chordReady = true;
        }
        if (!omega.allFinite()) {
            s.solvable = false;
            break;
        }
        // omega is the rotation that zeroes the linearised error: g + (S3 x S2) . omega = 0, i.e. J omega = e.
        if (const double size2 = omega.squaredNorm(); size2 > kMaxStep * kMaxStep) {
            omega *= kMaxStep / std::sqrt(size2);
        }
        step = eulerRateFromOmega(t, omega);
        s.mu += step;
        ++s.iterations;
        s.residual.noalias() = e - s.ev.jac * omega;
        lastStep = step.cwiseAbs().maxCoeff();
        if (lastStep < tolerance) {
            s.converged = true;
            break;
        }
    }
    if (s.converged) {
        s.branchOk = true;
        for (int m = 0; m < 4; ++m) {
            // sign(det[S1, S2, S3]) = sign(sin psi2): the branch the chain is assembled in. With g_m = 0 this
            // is the same test as comparing phi_m with the chain's closed-form IK on its configured branch.
            if ((s.ev.det[m] > 0 ? 1 : -1) != k.chains[static_cast<std::size_t>(m)].elbow) s.branchOk = false;
        }
    }
    return s;
}

inline double rms(const Vec4& v)
{
    return std::sqrt(v.squaredNorm() / 4.0);
}

/// wrapAngle for values that are usually in range already (skips the fmod).
inline double wrapped(double a)
{
    return a >= -kPi && a < kPi ? a : wrapAngle(a);
}

/// Normalises mu to mu1, mu3 in [-pi, pi), mu2 in [-pi/2, pi/2] (same rotation).
inline Vec3 canonicalEuler(const Vec3& mu)
{
    if (std::abs(mu[1]) > kPi / 2) return eulerXyzFromMatrix(eulerXyz(mu));
    Vec3 out = mu;
    out[0] = wrapped(out[0]);
    out[2] = wrapped(out[2]);
    return out;
}

/// sqrt(lambda_max / lambda_min) of a symmetric positive semi-definite 3x3 matrix (the 2-norm
/// condition of J when n = J^T J), by the closed-form eigenvalues of the characteristic cubic.
/// One acos and one sincos: a third of a general 3x3 eigensolver's cost.
inline double conditionFromNormal(const Mat3& n)
{
    const double q = n.trace() / 3.0;
    const double p1 = n(0, 1) * n(0, 1) + n(0, 2) * n(0, 2) + n(1, 2) * n(1, 2);
    const double d0 = n(0, 0) - q, d1 = n(1, 1) - q, d2 = n(2, 2) - q;
    const double p2 = d0 * d0 + d1 * d1 + d2 * d2 + 2 * p1;
    if (!(q > 0) || !std::isfinite(p2)) return std::numeric_limits<double>::infinity();
    if (p2 <= 1e-30 * q * q) return 1.0; // n = q I
    const double p = std::sqrt(p2 / 6.0);
    // det((n - q I) / p) / 2 = cos(3 phi)
    const double detB = d0 * (d1 * d2 - n(1, 2) * n(1, 2)) - n(0, 1) * (n(0, 1) * d2 - n(1, 2) * n(0, 2)) +
                        n(0, 2) * (n(0, 1) * n(1, 2) - d1 * n(0, 2));
    const double r = std::clamp(detB / (2 * p * p * p), -1.0, 1.0);
    const double phi = std::acos(r) / 3.0;
    const double c = std::cos(phi), s = std::sin(phi);
    const double largest = q + 2 * p * c;
    const double smallest = q + 2 * p * (-0.5 * c - 0.8660254037844386 * s); // cos(phi + 2 pi / 3)
    if (!(smallest > 0)) return std::numeric_limits<double>::infinity();
    return std::sqrt(largest / smallest);
}

inline double conditionOf(const Solve& s, int skip)
{
    if (skip == kAllChains) return conditionFromNormal(s.normal);
    Mat3 j3;
    Vec3 a, b, c;
    rowsWithout(s.ev.jac, skip, a, b, c);
    j3.row(0) = a.transpose();
    j3.row(1) = b.transpose();
    j3.row(2) = c.transpose();
    return conditionFromNormal(j3.transpose() * j3);
}

MasterForwardResult finish(const Solve& s, int skip, const MasterFkOptions& o)
{
    MasterForwardResult r;
    r.mu = canonicalEuler(s.mu);
    r.iterations = s.iterations;
    r.residual = rms(s.residual);
    r.encoderInconsistent = r.residual > o.residualFaultThreshold;
    if (!s.solvable) {
        r.status = MasterFkStatus::NearSingular;
        r.conditionNumber = std::numeric_limits<double>::infinity();
        return r;
    }
    if (!s.converged) {
        r.status = MasterFkStatus::NotConverged;
        r.conditionNumber = conditionOf(s, skip);
        return r;
    }
    r.conditionNumber = conditionOf(s, skip);
    if (!s.branchOk) {
        r.status = MasterFkStatus::BranchMismatch;
    } else if (!s.ev.regular || !(r.conditionNumber <= o.singularConditionLimit)) {
        r.status = MasterFkStatus::NearSingular;
    } else {
        r.status = MasterFkStatus::Converged;
    }
    return r;
}

/// Preference between two candidate solutions of a cold start (lower is better).
inline int rank(const MasterForwardResult& r)
{
    switch (r.status) {
    case MasterFkStatus::Converged: return r.encoderInconsistent ? 1 : 0;
    case MasterFkStatus::NearSingular: return 2;
    case MasterFkStatus::BranchMismatch: return 3;
    case MasterFkStatus::NotConverged: return 4;
    case MasterFkStatus::InvalidInput: return 5;
    }
    return 5;
}

/// Continuation from home: phi moves from the IK of home to the target in adaptive substeps, each
/// tracked by a few Newton steps (on the chains other than trackSkip) from the linear prediction; the
/// last substep solves with finalSkip to full tolerance. Linearly interpolated joint angles of four
/// chains are not exactly consistent, so tracking on three chains keeps every substep exactly solvable.
Solve continuation(const MasterConstants& k, const Vec4& phi, int trackSkip, int finalSkip, const MasterFkOptions& o)
{
    Solve last;
    if (!k.homeReachable) return last;
    Vec4 dphi;
    for (int m = 0; m < 4; ++m)
        dphi[m] = wrapAngle(phi[m] - k.phiHome[m]);
    double t = 0, h = kContinuationFirstStep, hPrev = 0;
    Vec3 mu = Vec3::Zero(), muPrev = Vec3::Zero();
    int total = 0;
    while (total <= kContinuationIterationBudget) {
        const double tn = std::min(1.0, t + h);
        const bool final = tn >= 1.0;
        const Setup setup = makeSetup(k, k.phiHome + tn * dphi);
        const Vec3 guess = hPrev > 0 ? Vec3(mu + (mu - muPrev) * ((tn - t) / hPrev)) : mu;
        Solve s = iterate(k, setup, guess, trackSkip, kContinuationTolerance, kContinuationStepIterations);
        total += s.iterations;
        if (s.converged && s.branchOk && s.solvable && final) {
            // Polish on the requested chains from the tracked pose.
            Solve f = iterate(k, setup, s.mu, finalSkip, o.tolerance, o.maxIterations);
            f.iterations += total;
            return f;
        }
        if (s.converged && s.branchOk && s.solvable) {
            muPrev = mu;
            mu = s.mu;
            hPrev = tn - t;
            t = tn;
            h = std::min(2.0 * h, kContinuationMaxStep);
        } else {
            h *= 0.5;
            if (h < kContinuationMinStep) break;
        }
    }
    last.iterations = total;
    return last;
}

/// Preferred of two candidates; iterations add up.
inline MasterForwardResult better(const MasterForwardResult& a, const MasterForwardResult& b)
{
    MasterForwardResult best = (rank(b) < rank(a) || (rank(b) == rank(a) && b.residual < a.residual)) ? b : a;
    best.iterations = a.iterations + b.iterations;
    return best;
}

/// Robust start without a previous pose: Gauss-Newton / Newton from home, then continuations from
/// home tracked on each triple of chains until one gives a consistent, branch-matching solution.
MasterForwardResult coldStart(const MasterConstants& k, const Setup& setup, const Vec4& phi, int skip,
                              const MasterFkOptions& o)
{
    MasterForwardResult best = finish(iterate(k, setup, Vec3::Zero(), skip, o.tolerance, o.maxIterations), skip, o);
    // A local minimum of the four-chain least squares can sit below the fault threshold; without a
    // previous pose only a residual at rounding level proves the start from home found the solution.
    if (rank(best) == 0 && best.residual < kColdAcceptResidual) return best;
    const int first = skip == kAllChains ? 3 : skip;
    for (int i = 0; i < 4; ++i) {
        const int track = (first + i) % 4;
        best = better(best, finish(continuation(k, phi, track, skip, o), skip, o));
        if (rank(best) == 0 && best.residual < kColdAcceptResidual) break;
    }
    return best;
}

inline bool finite(const Vec4& v)
{
    return v.allFinite();
}

const MasterConstants& constantsFor(const MasterGeometry& g, MasterFkState& state)
{
    if (!state.constantsValid || !(state.cachedGeometry == g)) {
        state.constants = MasterConstants::from(g);
        state.cachedGeometry = g;
        state.constantsValid = true;
    }
    return state.constants;
}

} // namespace

const char* toString(MasterIkStatus s)
{
    switch (s) {
    case MasterIkStatus::Ok: return "ok";
    case MasterIkStatus::Unreachable: return "unreachable";
    case MasterIkStatus::InvalidInput: return "invalid-input";
    }
    return "invalid-input";
}

const char* toString(MasterFkStatus s)
{
    switch (s) {
    case MasterFkStatus::Converged: return "converged";
    case MasterFkStatus::NotConverged: return "not-converged";
    case MasterFkStatus::NearSingular: return "near-singular";
    case MasterFkStatus::BranchMismatch: return "branch-mismatch";
    case MasterFkStatus::InvalidInput: return "invalid-input";
    }
    return "invalid-input";
}

MasterConstants MasterConstants::from(const MasterGeometry& g)
{
    MasterConstants k;
    for (std::size_t m = 0; m < 4; ++m) {
        const MasterChainGeometry& c = g.chains[m];
        MasterChainConstants& o = k.chains[m];
        const Mat3 r0b = rotZ(c.gamma01) * rotX(c.alpha01);
        o.b1 = r0b.col(0);
        o.b2 = r0b.col(1);
        o.b3 = r0b.col(2);
        o.v = rotZ(c.gamma34) * rotX(c.alpha34) * Vec3::UnitZ();
        o.s12 = std::sin(c.alpha12);
        o.c12 = std::cos(c.alpha12);
        o.s23 = std::sin(c.alpha23);
        o.c23 = std::cos(c.alpha23);
        o.elbow = c.elbow >= 0 ? 1 : -1;
    }
    const MasterInverseResult home = solveMasterInverse(k, Vec3::Zero());
    k.homeReachable = home.status == MasterIkStatus::Ok;
    k.phiHome = home.phi;
    return k;
}

MasterInverseResult solveMasterInverse(const MasterConstants& k, const Vec3& mu)
{
    MasterInverseResult out;
    if (!mu.allFinite()) return out;
    const Mat3 r = rotationOf(trigOf(mu));
    out.status = MasterIkStatus::Ok;
    for (int m = 0; m < 4; ++m) {
        const MasterChainConstants& c = k.chains[static_cast<std::size_t>(m)];
        const Vec3 s3 = r * c.v;
        const double r13 = c.b1.dot(s3), r23 = c.b2.dot(s3), r33 = c.b3.dot(s3);
        // A cos psi1 + B sin psi1 = C with A = -s12 r23, B = s12 r13: s12 rho sin(psi1 - theta) = C.
        const double rho = std::sqrt(r13 * r13 + r23 * r23);
        const double bigC = c.c23 - c.c12 * r33;
        const double reach = c.s12 * rho;
        if (!(std::abs(bigC) <= reach) || rho < 1e-12) {
            out.status = MasterIkStatus::Unreachable;
            out.failedChain = m;
            return out;
        }
        const double theta = std::atan2(r23, r13);
        const double delta = std::asin(std::clamp(bigC / reach, -1.0, 1.0));
        const double psi1 = c.elbow > 0 ? theta + delta : theta + kPi - delta;
        out.phi[m] = wrapAngle(psi1 - kPi / 2);
    }
    return out;
}

MasterInverseResult solveMasterInverse(const MasterGeometry& g, const Vec3& mu)
{
    return solveMasterInverse(MasterConstants::from(g), mu);
}

MasterForwardResult solveMasterForward(const MasterGeometry& g, const Vec4& phi, MasterFkState& state,
                                       const MasterFkOptions& options)
{
    if (!finite(phi) || options.maxIterations < 1) return {};
    const MasterConstants& k = constantsFor(g, state);
    const int skip = options.chains == MasterFkChains::Four ? kAllChains : 3;
    const Setup setup = makeSetup(k, phi);
    MasterForwardResult r;
    if (state.history > 0) {
        Vec3 guess = state.previous;
        if (state.history >= 2) {
            for (int i = 0; i < 3; ++i)
                guess[i] += wrapped(state.previous[i] - state.previous2[i]);
        }
        r = finish(iterate(k, setup, guess, skip, options.tolerance, options.maxIterations), skip, options);
        // An answer far from the prediction may be another root (the input jumped): unless it is a clean
        // solution, compare with a cold start. Near the prediction an inconsistency is a real fault.
        bool jumped = false;
        for (int i = 0; i < 3; ++i)
            jumped = jumped || std::abs(wrapped(r.mu[i] - guess[i])) > kTrackingJump;
        const bool accept = jumped
                                ? (r.status == MasterFkStatus::Converged && !r.encoderInconsistent)
                                : (r.status == MasterFkStatus::Converged || r.status == MasterFkStatus::NearSingular);
        if (accept) {
            if (r.status == MasterFkStatus::Converged) state.accept(r.mu);
            return r;
        }
        // The tracker lost the pose (a jump, a fault): start again robustly.
        const MasterForwardResult cold = coldStart(k, setup, phi, skip, options);
        r = better(cold, r);
        if (r.status == MasterFkStatus::Converged) {
            state.reset();
            state.accept(r.mu);
        }
        return r;
    }
    r = coldStart(k, setup, phi, skip, options);
    if (r.status == MasterFkStatus::Converged) {
        state.reset();
        state.accept(r.mu);
    }
    return r;
}

MasterForwardResult solveMasterForwardFrom(const MasterGeometry& g, const Vec4& phi, const Vec3& guess,
                                           const MasterFkOptions& options)
{
    if (!finite(phi) || !guess.allFinite() || options.maxIterations < 1) return {};
    const MasterConstants k = MasterConstants::from(g);
    const int skip = options.chains == MasterFkChains::Four ? kAllChains : 3;
    return finish(iterate(k, makeSetup(k, phi), guess, skip, options.tolerance, options.maxIterations), skip, options);
}

Vec4 masterConstraints(const MasterGeometry& g, const Vec3& mu, const Vec4& phi)
{
    const MasterConstants k = MasterConstants::from(g);
    const Setup setup = makeSetup(k, phi);
    const Mat3 r = rotationOf(trigOf(mu));
    Vec4 out;
    for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        out[m] = setup[i].s2.dot(r * k.chains[i].v) - k.chains[i].c23;
    }
    return out;
}

Vec4 masterConstraintsPaperEq8(const MasterGeometry& g, const Vec3& mu, const Vec4& phi)
{
    Vec4 out;
    const Mat3 ro = eulerXyz(mu); // eq. (1)
    for (std::size_t m = 0; m < 4; ++m) {
        const MasterChainGeometry& c = g.chains[m];
        const Mat3 r0b = rotZ(c.gamma01) * rotX(c.alpha01);
        const Mat3 r3t = rotX(-c.alpha34) * rotZ(-c.gamma34);                  // the paper prints -gamma01: a typo
        const Vec3 r = r0b.transpose() * ro * r3t.transpose() * Vec3::UnitZ(); // eq. (5)
        const double psi1 = phi[static_cast<int>(m)] + kPi / 2;
        const double s12 = std::sin(c.alpha12), c12 = std::cos(c.alpha12);
        const double s23 = std::sin(c.alpha23), c23 = std::cos(c.alpha23);
        const double a = r.z() - c12 * c23;
        const double b = s12 * (std::cos(psi1) * r.x() + std::sin(psi1) * r.y());
        out[static_cast<int>(m)] = a * a + b * b - (s12 * s23) * (s12 * s23); // eq. (8)
    }
    return out;
}

Mat43 masterConstraintJacobian(const MasterGeometry& g, const Vec3& mu, const Vec4& phi)
{
    const MasterConstants k = MasterConstants::from(g);
    const Setup setup = makeSetup(k, phi);
    const Mat3 r = rotationOf(trigOf(mu));
    const Mat3 e = eulerXyzRateMatrix(mu);
    Mat43 out;
    for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        const Vec3 s3 = r * k.chains[i].v;
        // dS3/dt = omega x S3, so dg/dt = S2 . (omega x S3) = (S3 x S2) . omega, omega = E(mu) dmu/dt.
        out.row(m) = s3.cross(setup[i].s2).transpose() * e;
    }
    return out;
}

bool masterJacobian(const MasterConstants& k, const Vec3& mu, const Vec4& phi, Mat43& jointFromOmega)
{
    const Setup setup = makeSetup(k, phi);
    const Mat3 r = rotationOf(trigOf(mu));
    bool ok = true;
    for (int m = 0; m < 4; ++m) {
        const auto i = static_cast<std::size_t>(m);
        const Vec3 s3 = r * k.chains[i].v;
        // dg/dt = (S3 x S2) . omega + det[S1, S2, S3] phiDot = 0 (dS2/dpsi1 = S1 x S2).
        const double det = setup[i].s1xs2.dot(s3);
        if (!(std::abs(det) >= 1e-6 * k.chains[i].s12 * k.chains[i].s23)) {
            ok = false;
            jointFromOmega.row(m).setZero();
            continue;
        }
        jointFromOmega.row(m) = setup[i].s2.cross(s3).transpose() / det;
    }
    return ok;
}

bool masterJacobian(const MasterGeometry& g, const Vec3& mu, const Vec4& phi, Mat43& jointFromOmega)
{
    return masterJacobian(MasterConstants::from(g), mu, phi, jointFromOmega);
}

double masterConditionNumber(const Mat43& jointFromOmega)
{
    const Eigen::JacobiSVD<Mat43> svd(jointFromOmega);
    const Vec3 sv = svd.singularValues(); // descending
    if (!(sv[2] > 0) || !std::isfinite(sv[0])) return std::numeric_limits<double>::infinity();
    return sv[0] / sv[2];
}

Vec4 distributePlatformTorque(const Mat43& jointFromOmega, const Vec3& platformTorque)
{
    Mat3 ninv;
    if (!invertSymmetric3(jointFromOmega.transpose() * jointFromOmega, ninv)) return Vec4::Zero();
    return jointFromOmega * (ninv * platformTorque);
}

} // namespace ns
