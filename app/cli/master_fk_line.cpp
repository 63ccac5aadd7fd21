#include "app/cli/master_fk_line.hpp"

#include "app/cli/cli_common.hpp"
#include "app/cli/cli_numbers.hpp"
#include "core/text/number_text.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <string_view>

namespace ns::cli {
namespace {

/// Writes `text` (a literal) at p; returns the end.
template <std::size_t N> char* put(char* p, const char (&text)[N])
{
    return std::copy(text, text + N - 1, p);
}

/// The answer in nlohmann's dump() order (its object keys sorted) and number form, written into
/// one buffer and appended at once (each number at most 24 characters, the status name short).
void appendAnswer(std::string& out, const MasterForwardResult& r)
{
    char line[384];
    char* p = put(line, "{\"condition\":");
    p = std::isfinite(r.conditionNumber) ? writeTidyJson(p, r.conditionNumber) : put(p, "null");
    p = r.encoderInconsistent ? put(p, ",\"encoder_inconsistent\":true") : put(p, ",\"encoder_inconsistent\":false");
    p = put(p, ",\"iterations\":");
    p = std::to_chars(p, p + 24, static_cast<long long>(r.iterations)).ptr;
    p = put(p, ",\"mu_deg\":[");
    p = writeTidyJson(p, rad2deg(r.mu[0]));
    *p++ = ',';
    p = writeTidyJson(p, rad2deg(r.mu[1]));
    *p++ = ',';
    p = writeTidyJson(p, rad2deg(r.mu[2]));
    p = put(p, "],\"residual\":");
    p = writeTidyJson(p, r.residual);
    p = put(p, ",\"status\":\"");
    const std::string_view status = toString(r.status); // plain ASCII names, nothing to escape
    p = std::copy_n(status.data(), std::min<std::size_t>(status.size(), 40), p);
    p = put(p, "\",\"tilt_deg\":");
    p = writeTidyJson(p, rad2deg(tiltOf(r.mu)));
    p = put(p, "}\n");
    out.append(line, p);
}

} // namespace

const std::vector<std::string>& MasterFkLines::fieldNames()
{
    static const std::vector<std::string> names = {"phi1_deg", "phi2_deg", "phi3_deg", "phi4_deg",
                                                   "mu1_deg",  "mu2_deg",  "mu3_deg"};
    return names;
}

MasterFkLines::MasterFkLines(const MasterGeometry& geometry, const MasterFkOptions& options)
    : geometry_(geometry), options_(options)
{
}

void MasterFkLines::run(std::string_view line, std::string& out)
{
    const std::vector<std::string>& names = fieldNames();
    std::array<double, 7> v{};
    const std::size_t n = scanNumberLine(line, names, v);
    if (n == kNoNumbers) return;
    checkFieldCount(n, 4, names);
    if (n != 4 && n != 7)
        throw UsageError("expected 4 numbers (phi1..phi4) or 7 (phi1..phi4 mu1..mu3), found " + std::to_string(n));
    checkAngles(std::span<const double>(v.data(), n), names);
    const Vec4 phi(deg2rad(v[0]), deg2rad(v[1]), deg2rad(v[2]), deg2rad(v[3]));
    MasterForwardResult r;
    if (n == 7) {
        r = solveMasterForwardFrom(geometry_, phi, Vec3(deg2rad(v[4]), deg2rad(v[5]), deg2rad(v[6])), options_);
        if (r.status == MasterFkStatus::Converged) {
            state_.reset(); // a given guess may be a jump: predict from it alone
            state_.accept(r.mu);
        }
    } else {
        r = solveMasterForward(geometry_, phi, state_, options_);
    }
    if (r.status != MasterFkStatus::Converged) allConverged_ = false;
    appendAnswer(out, r);
}

void checkAngles(std::span<const double> values, const std::vector<std::string>& names)
{
    for (std::size_t i = 0; i < values.size(); ++i) {
        if (std::abs(values[i]) > kAngleInputLimitDeg) {
            throw UsageError("field " + std::to_string(i + 1) + " (" + names[i] + "): value " + numberText(values[i]) +
                             " out of range [-360, 360] deg");
        }
    }
}

} // namespace ns::cli
