#include "ui/slice_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace ns::ui {

namespace {
constexpr double kMm = 1e3; // m -> mm
constexpr double kPiD = 3.14159265358979323846;

/// Distance (mm) from p to the segment a..b (plane coordinates, mm).
double segmentDistanceMm(const Vec3& p, const Vec3& a, const Vec3& b)
{
    const Vec3 d = b - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * d)).norm();
}

double minSpacingMm(const imaging::Volume& v)
{
    return v.spacing.minCoeff() * kMm;
}
} // namespace

const char* sliceOrientationName(SliceOrientation o)
{
    switch (o) {
    case SliceOrientation::Axial: return "Axial";
    case SliceOrientation::Sagittal: return "Sagittal";
    case SliceOrientation::Coronal: return "Coronal";
    case SliceOrientation::NeedleInPlane: return "Needle in plane";
    case SliceOrientation::NeedleOrthogonal: return "Needle at 90 deg";
    case SliceOrientation::NeedleTransverse: return "Transverse at tip";
    }
    return "?";
}

double greyOf(double hu, const WindowLevel& wl)
{
    const double low = wl.level - 0.5 * wl.window;
    return std::clamp((hu - low) / wl.window, 0.0, 1.0) * 255.0;
}

Vec3 SlicePlane::toLps(double aMm, double bMm, double cMm) const
{
    return origin + (aMm * u + bMm * v + cMm * normal()) / kMm;
}

Vec3 SlicePlane::toPlane(const Vec3& lps) const
{
    const Vec3 d = (lps - origin) * kMm;
    return {d.dot(u), d.dot(v), d.dot(normal())};
}

int scrollAxis(SliceOrientation o)
{
    switch (o) {
    case SliceOrientation::Sagittal: return 0;
    case SliceOrientation::Coronal: return 1;
    default: return 2;
    }
}

SlicePlane orthogonalPlane(SliceOrientation o, const Vec3& through)
{
    SlicePlane p;
    p.origin = through;
    switch (o) {
    case SliceOrientation::Sagittal:
        p.u = Vec3::UnitY();
        p.v = Vec3::UnitZ();
        break;
    case SliceOrientation::Coronal:
        p.u = Vec3::UnitX();
        p.v = Vec3::UnitZ();
        break;
    default: // axial, as seen from the feet
        p.u = Vec3::UnitX();
        p.v = -Vec3::UnitY();
        break;
    }
    return p;
}

SlicePlane needlePlaneRobot(SliceOrientation o, const Vec3& axis, const Vec3& centre, const Vec3& tip)
{
    const Vec3 a = axis.normalized();
    Vec3 e1 = Vec3::UnitX() - a.x() * a;
    if (e1.norm() < 1e-6) e1 = Vec3::UnitY() - a.y() * a;
    e1.normalize();
    const Vec3 e2 = a.cross(e1);
    SlicePlane p;
    switch (o) {
    case SliceOrientation::NeedleOrthogonal:
        p.origin = centre;
        p.u = e2;
        p.v = a;
        break;
    case SliceOrientation::NeedleTransverse:
        p.origin = tip;
        p.u = e1;
        p.v = e2;
        break;
    default:
        p.origin = centre;
        p.u = e1;
        p.v = a;
        break;
    }
    return p;
}

SlicePlane toImage(const SlicePlane& robotPlane, const imaging::RigidTransform& imageToRobot)
{
    const imaging::RigidTransform toLps = imageToRobot.inverse();
    return {toLps.apply(robotPlane.origin), toLps.rotation * robotPlane.u, toLps.rotation * robotPlane.v};
}

std::array<Vec3, 8> volumeCorners(const imaging::Volume& v)
{
    std::array<Vec3, 8> c;
    for (int n = 0; n < 8; ++n) {
        const Vec3 ijk((n & 1) ? v.dims[0] - 0.5 : -0.5, (n & 2) ? v.dims[1] - 0.5 : -0.5,
                       (n & 4) ? v.dims[2] - 0.5 : -0.5);
        c[static_cast<std::size_t>(n)] = v.ijkToLps(ijk);
    }
    return c;
}

Vec3 volumeCentre(const imaging::Volume& v)
{
    return v.ijkToLps(Vec3(0.5 * (v.dims[0] - 1), 0.5 * (v.dims[1] - 1), 0.5 * (v.dims[2] - 1)));
}

double volumeExtent(const imaging::Volume& v)
{
    Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (const Vec3& c : volumeCorners(v)) {
        lo = lo.cwiseMin(c);
        hi = hi.cwiseMax(c);
    }
    return (hi - lo).maxCoeff();
}

SliceField orthogonalField(const imaging::Volume& v, const SlicePlane& plane)
{
    double a0 = std::numeric_limits<double>::infinity(), b0 = a0, a1 = -a0, b1 = -a0;
    for (const Vec3& c : volumeCorners(v)) {
        const Vec3 p = plane.toPlane(c);
        a0 = std::min(a0, p.x());
        a1 = std::max(a1, p.x());
        b0 = std::min(b0, p.y());
        b1 = std::max(b1, p.y());
    }
    SliceField f;
    f.spacing = std::max(minSpacingMm(v), std::max(a1 - a0, b1 - b0) / (kMaxSlicePixels - 1));
    f.nx = static_cast<int>(std::ceil((a1 - a0) / f.spacing)) + 1;
    f.ny = static_cast<int>(std::ceil((b1 - b0) / f.spacing)) + 1;
    // Centred on the box's projection.
    f.a0 = 0.5 * (a0 + a1) - 0.5 * (f.nx - 1) * f.spacing;
    f.b0 = 0.5 * (b0 + b1) - 0.5 * (f.ny - 1) * f.spacing;
    return f;
}

SliceField squareField(const imaging::Volume& v, double sizeMm)
{
    SliceField f;
    f.spacing = std::max(minSpacingMm(v), sizeMm / (kMaxSlicePixels - 1));
    f.nx = f.ny = static_cast<int>(std::ceil(sizeMm / f.spacing)) + 1;
    f.a0 = f.b0 = -0.5 * (f.nx - 1) * f.spacing;
    return f;
}

Eigen::Matrix4d resliceAxes(const imaging::Volume& v, const SlicePlane& plane)
{
    Eigen::Matrix3d axes;
    axes.col(0) = plane.u;
    axes.col(1) = plane.v;
    axes.col(2) = plane.normal();
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    m.topLeftCorner<3, 3>() = v.direction.transpose() * axes;
    m.topRightCorner<3, 1>() = v.direction.transpose() * (plane.origin - v.origin) * kMm;
    return m;
}

double scrollStep(const imaging::Volume& v, SliceOrientation o)
{
    const int axis = scrollAxis(o);
    int best = 0;
    for (int i = 1; i < 3; ++i) {
        if (std::abs(v.direction(axis, i)) > std::abs(v.direction(axis, best))) best = i;
    }
    return v.spacing[best];
}

bool insideVolume(const imaging::Volume& v, const Vec3& ijk)
{
    for (int i = 0; i < 3; ++i) {
        if (!(ijk[i] >= -0.5 && ijk[i] <= v.dims[static_cast<std::size_t>(i)] - 0.5)) return false;
    }
    return true;
}

std::vector<Eigen::Vector2d> capsuleSection(const CapsuleOverlay& capsuleLps, const SlicePlane& plane, int segments)
{
    const Vec3 a = plane.toPlane(capsuleLps.from), b = plane.toPlane(capsuleLps.to);
    const double r = capsuleLps.radius * kMm;
    // A point of the cut: where the axis crosses the plane, else below the end nearest to it.
    Vec3 q;
    if ((a.z() <= 0) != (b.z() <= 0)) {
        q = a + (a.z() / (a.z() - b.z())) * (b - a);
    } else {
        q = std::abs(a.z()) < std::abs(b.z()) ? a : b;
    }
    if (std::abs(q.z()) >= r - 1e-9) return {};
    q.z() = 0;
    // The cut is convex: along each ray from q, bisect for the surface.
    const double reach = (q - 0.5 * (a + b)).norm() + 0.5 * (b - a).norm() + r;
    std::vector<Eigen::Vector2d> out;
    out.reserve(static_cast<std::size_t>(segments));
    for (int n = 0; n < segments; ++n) {
        const double angle = 2 * kPiD * n / segments;
        const Vec3 d(std::cos(angle), std::sin(angle), 0);
        double lo = 0, hi = reach;
        for (int it = 0; it < 60 && hi - lo > 1e-9; ++it) {
            const double mid = 0.5 * (lo + hi);
            (segmentDistanceMm(q + mid * d, a, b) <= r ? lo : hi) = mid;
        }
        const Vec3 p = q + lo * d;
        out.emplace_back(p.x(), p.y());
    }
    return out;
}

} // namespace ns::ui
