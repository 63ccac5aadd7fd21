#include "hardware/sim/phantom_features.hpp"

#include "core/text/number_text.hpp"
#include "hardware/sim/tissue_model.hpp"

#include <algorithm>
#include <cmath>

namespace ns::sim {

namespace {

std::string mmText(double m)
{
    return formatDecimal(m * 1e3, 6) + " mm";
}

Vec3 readPointMm(const JsonReader& r, std::string_view key)
{
    const Json& arr = r.array(key, 3);
    Vec3 v;
    for (std::size_t i = 0; i < 3; ++i) {
        const std::string field = r.fieldPath(key) + "[" + std::to_string(i) + "]";
        if (!arr[i].is_number()) throw ConfigError(field, "expected a number (mm)");
        const double x = arr[i].get<double>();
        if (!std::isfinite(x) || std::abs(x) > 1000)
            throw ConfigError(field, "value must be a finite number within [-1000, 1000] mm");
        v[static_cast<Eigen::Index>(i)] = x * 1e-3;
    }
    return v;
}

void allowKeys(const JsonReader& r, std::initializer_list<std::string_view> keys)
{
    for (auto it = r.json().begin(); it != r.json().end(); ++it)
        if (std::find(keys.begin(), keys.end(), it.key()) == keys.end())
            throw ConfigError(r.fieldPath(it.key()), "unknown key");
}

} // namespace

PhantomFeatures PhantomFeatures::defaults()
{
    PhantomFeatures f;
    f.sizeX = f.sizeY = 0.100;
    const Vec3 centres[] = {{0.025, 0.020, -0.010},   {-0.025, 0.018, -0.015}, {0.022, -0.024, -0.025},
                            {-0.020, -0.022, -0.035}, {0.030, 0.005, -0.050},  {-0.028, -0.005, -0.055}};
    f.beadCount = 6;
    for (std::size_t n = 0; n < 6; ++n)
        f.beads[n] = {centres[n], 1.5e-3};
    f.hasVessel = true;
    f.vessel = {"vessel", Vec3(0.016, -0.035, -0.032), Vec3(0.016, 0.035, -0.048), 1.5e-3};
    return f;
}

PhantomFeatures PhantomFeatures::fromJson(const JsonReader& phantom)
{
    PhantomFeatures f;
    if (phantom.has("size_mm")) {
        const Json& size = phantom.array("size_mm", 2);
        for (std::size_t i = 0; i < 2; ++i) {
            const std::string field = phantom.fieldPath("size_mm") + "[" + std::to_string(i) + "]";
            if (!size[i].is_number() || !(size[i].get<double>() >= 10 && size[i].get<double>() <= 1000))
                throw ConfigError(field, "expected a lateral size within [10, 1000] mm");
        }
        f.sizeX = size[0].get<double>() * 1e-3;
        f.sizeY = size[1].get<double>() * 1e-3;
    }
    if (phantom.has("beads")) {
        const Json& beads = phantom.array("beads");
        if (beads.size() < kMinPhantomBeads || beads.size() > kMaxPhantomBeads)
            phantom.fail("beads", "expected " + std::to_string(kMinPhantomBeads) + " to " +
                                      std::to_string(kMaxPhantomBeads) + " fiducial beads, found " +
                                      std::to_string(beads.size()));
        f.beadCount = static_cast<int>(beads.size());
        for (std::size_t n = 0; n < beads.size(); ++n) {
            const JsonReader b = phantom.element("beads", n);
            allowKeys(b, {"centre_mm", "radius_mm"});
            f.beads[n] = {readPointMm(b, "centre_mm"), b.lengthMm("radius_mm", 0.25, 5)};
        }
    }
    if (phantom.has("vessel") && !phantom.json().at("vessel").is_null()) {
        const JsonReader v = phantom.object("vessel");
        allowKeys(v, {"name", "from_mm", "to_mm", "radius_mm"});
        f.hasVessel = true;
        f.vessel = {v.string("name"), readPointMm(v, "from_mm"), readPointMm(v, "to_mm"),
                    v.lengthMm("radius_mm", 0.25, 10)};
    }
    return f;
}

void targetPath(const PhantomParams& p, Vec3& from, Vec3& to)
{
    from = p.entryPoint;
    to = p.hasTarget ? p.target.centre : Vec3(p.entryPoint - Vec3(0, 0, p.totalThickness()));
}

bool insidePhantom(const PhantomParams& p, const Vec3& point, double margin)
{
    const Vec3 d = point - p.entryPoint;
    const PhantomFeatures& f = p.features;
    return std::abs(d.x()) <= f.sizeX / 2 - margin && std::abs(d.y()) <= f.sizeY / 2 - margin && d.z() <= -margin &&
           d.z() >= -p.totalThickness() + margin;
}

void validatePhantomFeatures(const PhantomParams& p, const std::string& path)
{
    const auto field = [&](const std::string& key) { return path.empty() ? key : path + "." + key; };
    const PhantomFeatures& f = p.features;
    if (!(f.sizeX > 0 && f.sizeY > 0)) throw ConfigError(field("size_mm"), "must be positive");
    if (f.beadCount != 0 && (f.beadCount < kMinPhantomBeads || f.beadCount > kMaxPhantomBeads))
        throw ConfigError(field("beads"), "expected 4 to 6 fiducial beads, found " + std::to_string(f.beadCount));
    Vec3 from, to;
    targetPath(p, from, to);
    for (int n = 0; n < f.beadCount; ++n) {
        const PhantomBead& b = f.beads[static_cast<std::size_t>(n)];
        const std::string bp = field("beads[" + std::to_string(n) + "]");
        if (!(b.radius > 0)) throw ConfigError(bp + ".radius_mm", "must be positive");
        if (!insidePhantom(p, b.centre, b.radius))
            throw ConfigError(bp + ".centre_mm", "the bead (radius " + mmText(b.radius) +
                                                     ") is not wholly inside the phantom (lateral size_mm, between "
                                                     "the surface and the bottom)");
        const double clearance = distanceToSegment(b.centre, from, to) - b.radius;
        if (clearance < kPathClearance)
            throw ConfigError(bp + ".centre_mm", "the bead is " + mmText(clearance) +
                                                     " from the target path (entry point to target); at least " +
                                                     mmText(kPathClearance) + " needed");
    }
    if (!f.hasVessel) return;
    const PhantomVessel& v = f.vessel;
    const std::string vp = field("vessel");
    if (v.name.empty()) throw ConfigError(vp + ".name", "must not be empty");
    if (!(v.radius > 0)) throw ConfigError(vp + ".radius_mm", "must be positive");
    if (!insidePhantom(p, v.from, 0)) throw ConfigError(vp + ".from_mm", "is not inside the phantom");
    if (!insidePhantom(p, v.to, 0)) throw ConfigError(vp + ".to_mm", "is not inside the phantom");
    const double clearance = segmentDistance(v.from, v.to, from, to) - v.radius;
    if (clearance < kPathClearance)
        throw ConfigError(vp, "the vessel's wall is " + mmText(clearance) +
                                  " from the target path (entry point to target); at least " + mmText(kPathClearance) +
                                  " needed (it must lie beside the path, not on it)");
}

} // namespace ns::sim
