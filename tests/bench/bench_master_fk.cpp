// Master forward kinematics: per-solve time while tracking a 1 kHz, 30 deg/s trajectory (warm
// start), the same solve as one line of `needlesteer master-fk` (parse, solve, JSON), a cold solve from home, the
// closed-form IK, and a generic baseline on the same inputs: Eigen's (unsupported) Levenberg-Marquardt on the same
// residuals g with the same analytic Jacobian, the same tolerance and the same warm start (linear prediction from the
// last two poses).
#include "app/cli/master_fk_line.hpp"
#include "core/kinematics/master_kinematics.hpp"

#include <benchmark/benchmark.h>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <unsupported/Eigen/NonLinearOptimization>
#include <unsupported/Eigen/NumericalDiff>
#include <vector>

using namespace ns;

namespace {

Vec3 poseFrom(double tilt, double azimuth, double roll)
{
    const Vec3 a(std::sin(tilt) * std::cos(azimuth), std::sin(tilt) * std::sin(azimuth), std::cos(tilt));
    return {std::atan2(-a.y(), a.z()), std::asin(a.x()), roll};
}

double rotationDistance(const Vec3& a, const Vec3& b)
{
    const Mat3 m = eulerXyz(a).transpose() * eulerXyz(b);
    const Vec3 axis(m(2, 1) - m(1, 2), m(0, 2) - m(2, 0), m(1, 0) - m(0, 1));
    return std::asin(std::min(1.0, 0.5 * axis.norm()));
}

struct Trajectory {
    std::vector<Vec3> mu;
    std::vector<Vec4> phi;
};

/// 8 s at 1 kHz of a Lissajous path in tilt (5..45 deg) and roll (+-55 deg); peak speed 30 deg/s.
const Trajectory& trajectory()
{
    static const Trajectory t = [] {
        Trajectory out;
        const MasterGeometry g = MasterGeometry::defaults();
        for (int i = 0; i < 8000; ++i) {
            const double s = i * 1e-3;
            const double tilt = deg2rad(25) + deg2rad(20) * std::sin(2 * kPi * 0.11 * s);
            const double azimuth = 2 * kPi * 0.07 * s + 0.6 * std::sin(2 * kPi * 0.13 * s);
            const double roll = deg2rad(55) * std::sin(2 * kPi * 0.061 * s + 0.4);
            out.mu.push_back(poseFrom(tilt, azimuth, roll));
            out.phi.push_back(solveMasterInverse(g, out.mu.back()).phi);
        }
        return out;
    }();
    return t;
}

/// Walks the trajectory forth and back so the input stays continuous however long the benchmark runs.
struct PingPong {
    std::size_t i = 1, n;
    int dir = 1;
    explicit PingPong(std::size_t size) : n(size) {}
    std::size_t next()
    {
        if (i + 1 >= n) dir = -1;
        if (i == 0) dir = 1;
        i = static_cast<std::size_t>(static_cast<long>(i) + dir);
        return i;
    }
};

void warm(benchmark::State& st, MasterFkChains chains)
{
    const MasterGeometry g = MasterGeometry::defaults();
    const Trajectory& t = trajectory();
    MasterFkOptions o;
    o.chains = chains;
    MasterFkState s;
    s.accept(t.mu[0]);
    s.accept(t.mu[1]);
    PingPong walk(t.mu.size());
    std::int64_t iterations = 0, failures = 0;
    double worst = 0;
    for (auto _ : st) {
        const std::size_t k = walk.next();
        const MasterForwardResult r = solveMasterForward(g, t.phi[k], s, o);
        benchmark::DoNotOptimize(r);
        iterations += r.iterations;
        failures += r.status != MasterFkStatus::Converged;
        if ((k & 255) == 0) worst = std::max(worst, rotationDistance(r.mu, t.mu[k])); // sampled, cheap
    }
    st.counters["iter_per_solve"] = benchmark::Counter(static_cast<double>(iterations) / st.iterations());
    st.counters["failures"] = static_cast<double>(failures);
    st.counters["max_err_rad"] = worst;
}

void BM_MasterFkWarmFourChains(benchmark::State& st)
{
    warm(st, MasterFkChains::Four);
}
void BM_MasterFkWarmThreeChains(benchmark::State& st)
{
    warm(st, MasterFkChains::Three);
}

/// Cold: no previous pose (state reset, constants kept as a device would), over 512 workspace poses.
void BM_MasterFkColdFromHome(benchmark::State& st)
{
    const MasterGeometry g = MasterGeometry::defaults();
    std::vector<Vec3> mu;
    std::vector<Vec4> phi;
    std::uint64_t x = 12345;
    const auto uniform = [&x] {
        x = x * 6364136223846793005ULL + 1442695040888963407ULL;
        return static_cast<double>(x >> 11) * 0x1.0p-53;
    };
    for (int i = 0; i < 512; ++i) {
        const double tilt = std::acos(1 - uniform() * (1 - std::cos(deg2rad(50))));
        mu.push_back(poseFrom(tilt, 2 * kPi * uniform(), deg2rad(120 * uniform() - 60)));
        phi.push_back(solveMasterInverse(g, mu.back()).phi);
    }
    MasterFkState s;
    std::size_t k = 0;
    std::int64_t iterations = 0, failures = 0;
    double worst = 0;
    for (auto _ : st) {
        s.reset();
        const MasterForwardResult r = solveMasterForward(g, phi[k], s);
        benchmark::DoNotOptimize(r);
        iterations += r.iterations;
        failures += r.status != MasterFkStatus::Converged;
        worst = std::max(worst, rotationDistance(r.mu, mu[k]));
        k = (k + 1) % mu.size();
    }
    st.counters["iter_per_solve"] = benchmark::Counter(static_cast<double>(iterations) / st.iterations());
    st.counters["failures"] = static_cast<double>(failures);
    st.counters["max_err_rad"] = worst;
}

/// `needlesteer master-fk` per input line, without the process's stdin/stdout: the command's own
/// per-line function (parse with from_chars, the same warm-started solve as BM_MasterFkWarmFourChains,
/// the JSON answer written into a buffer) on lines of the same trajectory in degrees, shortest text.
void BM_MasterFkBatchLine(benchmark::State& st)
{
    const Trajectory& t = trajectory();
    std::vector<std::string> lines;
    for (const Vec4& phi : t.phi) {
        std::string line;
        for (int j = 0; j < 4; ++j) {
            char buf[32];
            const auto r = std::to_chars(buf, buf + sizeof buf, rad2deg(phi[j]));
            line.append(buf, r.ptr).push_back(j < 3 ? ' ' : '\n');
        }
        lines.push_back(std::move(line));
    }
    ns::cli::MasterFkLines command(MasterGeometry::defaults(), MasterFkOptions{});
    PingPong walk(lines.size());
    std::string out;
    out.reserve(1 << 16);
    std::int64_t bytes = 0;
    for (auto _ : st) {
        const std::string& line = lines[walk.next()];
        command.run(std::string_view(line).substr(0, line.size() - 1), out); // getline drops the '\n'
        if (out.size() > (1 << 15)) {
            bytes += static_cast<std::int64_t>(out.size());
            out.clear();
        }
    }
    benchmark::DoNotOptimize(out.data());
    st.counters["out_bytes_per_line"] =
        benchmark::Counter(static_cast<double>(bytes + static_cast<std::int64_t>(out.size())) / st.iterations());
    st.counters["all_converged"] = command.allConverged() ? 1 : 0;
}

void BM_MasterIk(benchmark::State& st)
{
    const MasterConstants k = MasterConstants::from(MasterGeometry::defaults());
    const Trajectory& t = trajectory();
    PingPong walk(t.mu.size());
    for (auto _ : st) {
        const MasterInverseResult r = solveMasterInverse(k, t.mu[walk.next()]);
        benchmark::DoNotOptimize(r);
    }
}

/// The residuals g_m = S2 . S3 - cos(a23) of all four chains and their analytic Jacobian
/// (S3 x S2)^T E(mu), from the same precomputed constants the solver uses.
struct ChainResiduals {
    using Scalar = double;
    using InputType = Eigen::VectorXd;
    using ValueType = Eigen::VectorXd;
    using JacobianType = Eigen::MatrixXd;
    enum { InputsAtCompileTime = Eigen::Dynamic, ValuesAtCompileTime = Eigen::Dynamic };

    const MasterConstants* k = nullptr;
    std::array<Vec3, 4> s2{};

    void setPhi(const Vec4& phi)
    {
        for (std::size_t m = 0; m < 4; ++m) {
            const MasterChainConstants& c = k->chains[m];
            const double cp = std::cos(phi[static_cast<int>(m)]), sp = std::sin(phi[static_cast<int>(m)]);
            s2[m] = c.s12 * (cp * c.b1 + sp * c.b2) + c.c12 * c.b3;
        }
    }
    int inputs() const { return 3; }
    int values() const { return 4; }
    int operator()(const Eigen::VectorXd& x, Eigen::VectorXd& f) const
    {
        const Mat3 r = eulerXyz(Vec3(x[0], x[1], x[2]));
        for (std::size_t m = 0; m < 4; ++m)
            f[static_cast<int>(m)] = s2[m].dot(r * k->chains[m].v) - k->chains[m].c23;
        return 0;
    }
    int df(const Eigen::VectorXd& x, Eigen::MatrixXd& j) const
    {
        const Vec3 mu(x[0], x[1], x[2]);
        const Mat3 r = eulerXyz(mu);
        const Mat3 e = eulerXyzRateMatrix(mu);
        for (std::size_t m = 0; m < 4; ++m) {
            j.row(static_cast<int>(m)) = (r * k->chains[m].v).cross(s2[m]).transpose() * e;
        }
        return 0;
    }
};

/// LM on g from the same prediction; with the analytic Jacobian (the strong baseline) or with
/// Eigen's forward differences (the generic use: only the residuals are given).
template <typename Functor> void levenbergMarquardt(benchmark::State& st)
{
    const MasterConstants constants = MasterConstants::from(MasterGeometry::defaults());
    const Trajectory& t = trajectory();
    const MasterFkOptions options; // the same tolerance as the solver's
    PingPong walk(t.mu.size());
    Vec3 previous = t.mu[1], previous2 = t.mu[0];
    Functor functor;
    ChainResiduals& residuals = functor;
    residuals.k = &constants;
    std::int64_t iterations = 0, evaluations = 0, failures = 0;
    double worst = 0;
    for (auto _ : st) {
        const std::size_t k = walk.next();
        residuals.setPhi(t.phi[k]);
        Eigen::VectorXd x = previous + (previous - previous2); // the same linear prediction
        Eigen::LevenbergMarquardt<Functor> lm(functor);
        lm.parameters.xtol = options.tolerance;
        lm.parameters.ftol = options.tolerance * options.tolerance;
        const auto status = lm.minimize(x);
        benchmark::DoNotOptimize(x);
        iterations += lm.iter;
        evaluations += lm.nfev;
        failures += status <= 0 || status >= Eigen::LevenbergMarquardtSpace::TooManyFunctionEvaluation;
        previous2 = previous;
        previous = Vec3(x[0], x[1], x[2]);
        if ((k & 255) == 0) worst = std::max(worst, rotationDistance(previous, t.mu[k]));
    }
    st.counters["iter_per_solve"] = benchmark::Counter(static_cast<double>(iterations) / st.iterations());
    st.counters["fev_per_solve"] = benchmark::Counter(static_cast<double>(evaluations) / st.iterations());
    st.counters["failures"] = static_cast<double>(failures);
    st.counters["max_err_rad"] = worst;
}

void BM_LevenbergMarquardtAnalyticJacobian(benchmark::State& st)
{
    levenbergMarquardt<ChainResiduals>(st);
}
void BM_LevenbergMarquardtNumericalDiff(benchmark::State& st)
{
    levenbergMarquardt<Eigen::NumericalDiff<ChainResiduals>>(st);
}

} // namespace

BENCHMARK(BM_MasterFkWarmFourChains);
BENCHMARK(BM_MasterFkWarmThreeChains);
BENCHMARK(BM_MasterFkColdFromHome);
BENCHMARK(BM_MasterFkBatchLine);
BENCHMARK(BM_MasterIk);
BENCHMARK(BM_LevenbergMarquardtAnalyticJacobian);
BENCHMARK(BM_LevenbergMarquardtNumericalDiff);

BENCHMARK_MAIN();
