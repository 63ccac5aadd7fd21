#pragma once
// The image views' geometry, without VTK: the planes of the six views in LPS, the reslicing
// matrix from a plane's coordinates to the volume's, the field each view shows, the step of one
// voxel, and the overlays cut or projected onto a plane. A plane's own coordinates (a, b, c) are
// millimetres from its origin along u (screen right), v (screen up) and their normal u x v.
#include "ui/slice_view_state.hpp"

#include <Eigen/Geometry>
#include <vector>

namespace ns::ui {

/// A plane in LPS: origin (m) and orthonormal in-plane axes u (screen right) and v (screen up).
struct SlicePlane {
    Vec3 origin = Vec3::Zero();
    Vec3 u = Vec3::UnitX();
    Vec3 v = Vec3::UnitY();
    Vec3 normal() const { return u.cross(v); }
    /// LPS (m) of the plane point (a, b) mm, c mm off the plane along normal().
    Vec3 toLps(double aMm, double bMm, double cMm = 0) const;
    /// (a, b, c) mm of an LPS point (m).
    Vec3 toPlane(const Vec3& lps) const;
};

/// The LPS axis an orthogonal view scrolls along (0 x, 1 y, 2 z) and its in-plane axes.
int scrollAxis(SliceOrientation o);
/// The orthogonal plane of `o` through `through` (LPS, m): axial u = +x (L), v = -y (A); sagittal
/// u = +y (P), v = +z (S); coronal u = +x (L), v = +z (S).
SlicePlane orthogonalPlane(SliceOrientation o, const Vec3& through);

/// The needle's planes in the robot frame (m), from its axis (unit, out of the body) and two of
/// its points: NeedleInPlane spans e1 (the robot's x made normal to the axis, y if the axis is
/// along x) and the axis; NeedleOrthogonal spans e2 = axis x e1 and the axis; both have the axis
/// up on screen and their origin at `centre`. NeedleTransverse spans e1, e2 at `tip`.
SlicePlane needlePlaneRobot(SliceOrientation o, const Vec3& axis, const Vec3& centre, const Vec3& tip);
/// A robot-frame plane in LPS through the registration (imageToRobot's inverse).
SlicePlane toImage(const SlicePlane& robotPlane, const imaging::RigidTransform& imageToRobot);

/// The volume's box in LPS (m): the corners of the voxel grid, half a voxel outside the centres.
std::array<Vec3, 8> volumeCorners(const imaging::Volume& v);
/// The centre of the volume's box (LPS, m).
Vec3 volumeCentre(const imaging::Volume& v);
/// The largest extent of the box along LPS x, y or z (m).
double volumeExtent(const imaging::Volume& v);

/// The region of the plane a view reslices: [a0, a0 + (nx - 1) s] x [b0, b0 + (ny - 1) s] mm.
struct SliceField {
    double a0 = 0, b0 = 0; ///< mm, the first pixel's centre
    double spacing = 1;    ///< mm between pixel centres
    int nx = 1, ny = 1;
};
constexpr int kMaxSlicePixels = 512; ///< per side: the pixel spacing grows for larger fields
/// The field covering the volume's box projected onto an orthogonal plane (its in-plane bounds).
SliceField orthogonalField(const imaging::Volume& v, const SlicePlane& plane);
/// A square field of `sizeMm`, centred on the plane's origin.
SliceField squareField(const imaging::Volume& v, double sizeMm);

/// The 4x4 (row-major) matrix taking the plane's (a, b, c) mm to the volume's continuous voxel
/// index times its spacing (mm): VTK's reslice axes for an image with origin 0 and no direction.
Eigen::Matrix4d resliceAxes(const imaging::Volume& v, const SlicePlane& plane);

/// One voxel along an orthogonal view's scroll axis (m): the spacing of the volume's axis that is
/// nearest to the LPS axis (for the phantom's rotated CT, 0.5 or 1 mm).
double scrollStep(const imaging::Volume& v, SliceOrientation o);

/// The continuous voxel index lies in the volume (within half a voxel of the outer centres).
bool insideVolume(const imaging::Volume& v, const Vec3& ijk);

/// The boundary of the capsule's cut by the plane (plane coordinates a, b in mm), a convex closed
/// polygon of `segments` points; empty if the plane misses the capsule. Every point is within
/// 1e-6 mm of the capsule's surface.
std::vector<Eigen::Vector2d> capsuleSection(const CapsuleOverlay& capsuleLps, const SlicePlane& plane,
                                            int segments = 64);

} // namespace ns::ui
