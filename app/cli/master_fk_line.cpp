#include "app/cli/master_fk_line.hpp"

#include "app/cli/cli_common.hpp"
#include "app/cli/cli_numbers.hpp"

#include <array>
#include <charconv>
#include <cmath>

namespace ns::cli {
namespace {

void appendDegrees(std::string& out, double rad)
{
    appendTidyJsonNumber(out, rad2deg(rad));
}

void appendInteger(std::string& out, long long v)
{
    char buf[24];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    out.append(buf, r.ptr);
}

/// The answer in nlohmann's dump() order (its object keys sorted) and number form.
void appendAnswer(std::string& out, const MasterForwardResult& r)
{
    out += "{\"condition\":";
    if (std::isfinite(r.conditionNumber))
        appendTidyJsonNumber(out, r.conditionNumber);
    else
        out += "null";
    out += r.encoderInconsistent ? ",\"encoder_inconsistent\":true" : ",\"encoder_inconsistent\":false";
    out += ",\"iterations\":";
    appendInteger(out, r.iterations);
    out += ",\"mu_deg\":[";
    appendDegrees(out, r.mu[0]);
    out += ',';
    appendDegrees(out, r.mu[1]);
    out += ',';
    appendDegrees(out, r.mu[2]);
    out += "],\"residual\":";
    appendTidyJsonNumber(out, r.residual);
    out += ",\"status\":\"";
    out += toString(r.status); // plain ASCII names, nothing to escape
    out += "\",\"tilt_deg\":";
    appendDegrees(out, tiltOf(r.mu));
    out += "}\n";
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
