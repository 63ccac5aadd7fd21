#pragma once
// Small building blocks of the 3D scenes: rigid parts are built once as polydata in their own
// frame, and each frame only their actor's 4x4 matrix changes (no pipeline re-execution, no
// allocation per frame). Scene units are millimetres.
#include "core/kinematics/rotations.hpp"

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <vector>
#include <vtkSmartPointer.h>

class vtkActor;
class vtkMatrix4x4;
class vtkPolyData;
class vtkRenderer;

namespace ns::ui::scene {

/// Rate limit for the scenes' overlay texts: VTK rasterises a text with FreeType and uploads it as
/// a texture on every change, which at display rate cost about a tenth of the frame. A changed
/// text is shown at once if the last refresh is kInterval old, else it is left pending (the
/// window updates the scene again while textPending()).
class TextRefresh {
public:
    static constexpr std::chrono::milliseconds kInterval{100};
    /// A text changed: true if it may be shown now (then it counts as shown).
    bool allow()
    {
        const auto now = std::chrono::steady_clock::now();
        if (shownOnce_ && now - shownAt_ < kInterval) {
            pending_ = true;
            return false;
        }
        shownOnce_ = true;
        shownAt_ = now;
        pending_ = false;
        ++shown_;
        return true;
    }
    /// Texts shown so far (allow() said yes): a change the view must render.
    std::uint64_t shownCount() const { return shown_; }
    /// Nothing waits to be shown any more.
    void settle() { pending_ = false; }
    bool pending() const { return pending_; }

private:
    std::chrono::steady_clock::time_point shownAt_{};
    bool shownOnce_ = false;
    bool pending_ = false;
    std::uint64_t shown_ = 0;
};

/// Level of detail: the segments around a round part of radius `radiusMm` such that its polygon's
/// sag, r (1 - cos(pi / N)), stays within half a pixel at the finest scale it is seen at
/// (`mmPerPixel`); even, 8 to 64. With software OpenGL the scenes' cost was mostly vertices: the
/// defaults below (36 x 18 per sphere) drew joints 10-20 pixels wide with a thousand triangles.
int segmentsFor(double radiusMm, double mmPerPixel);
/// The same for a sphere (vtkSphereSource's phi resolution; theta is twice it).
inline int sphereResolutionFor(double radiusMm, double mmPerPixel)
{
    return segmentsFor(radiusMm, mmPerPixel) / 2;
}
/// The finest scales the console shows its scenes at (mm of scene per pixel, view_change.hpp):
/// the slave's main view, its close-up inset, the master's view.
inline constexpr double kSlaveViewMmPerPixel = 0.3;
inline constexpr double kCloseUpMmPerPixel = 0.1;
inline constexpr double kMasterViewMmPerPixel = 0.5;
/// Triangles the visible actors of a renderer draw (polygons and strips as triangles), for tests.
std::size_t triangleCount(vtkRenderer* renderer);

/// A closed flat ring (annulus) of the given radii and thickness, centred on the origin in the
/// x-y plane, spanning z in [-thickness/2, thickness/2].
vtkSmartPointer<vtkPolyData> annulus(double innerRadius, double outerRadius, double thickness, int segments = 72);
/// Unit cylinder along +z from z = 0 to z = 1, radius 1, capped (scale it with a matrix).
vtkSmartPointer<vtkPolyData> unitCylinderZ(int segments = 24);
/// Cylinder along +z from z0 to z1 of the given radius, capped.
vtkSmartPointer<vtkPolyData> cylinderZ(double radius, double z0, double z1, int segments = 24);
/// Sphere of the given radius at centre.
vtkSmartPointer<vtkPolyData> sphere(const Vec3& centre, double radius, int resolution = 18);
/// Cylinder of the given radius between two points, capped.
vtkSmartPointer<vtkPolyData> cylinderBetween(const Vec3& a, const Vec3& b, double radius, int segments = 20);
/// A tube of radius tubeRadius along the arc on the sphere |p| = sphereRadius from the unit
/// direction `from` towards `to` (great circle), `angle` rad long (need not reach `to`).
/// The arc's rings are spaced so that its centre line's sag stays within half a pixel at
/// `mmPerPixel` (0: every 3 degrees).
vtkSmartPointer<vtkPolyData> arcTube(const Vec3& from, const Vec3& to, double angle, double sphereRadius,
                                     double tubeRadius, int segments = 16, double mmPerPixel = 0);
/// A closed tube along a polyline.
vtkSmartPointer<vtkPolyData> tube(const std::vector<Vec3>& line, double radius, int segments = 16);
/// A ring-shaped tube: circle of the given radius about `centre` in the plane normal to `normal`.
vtkSmartPointer<vtkPolyData> circleTube(const Vec3& centre, const Vec3& normal, double radius, double tubeRadius,
                                        int segments = 72, int tubeSegments = 12);
/// A box with the given bounds (mm).
vtkSmartPointer<vtkPolyData> box(const Vec3& lo, const Vec3& hi);
/// Appends several polydata into one.
vtkSmartPointer<vtkPolyData> merge(std::initializer_list<vtkSmartPointer<vtkPolyData>> parts);

/// An actor drawing `data` with a colour; it owns a user matrix (identity) for its pose.
vtkSmartPointer<vtkActor> makeActor(vtkPolyData* data, const Vec3& rgb, double opacity = 1.0);

/// One headlight: VTK's cheapest lighting shader (a second, directional light from above cost
/// about a fifth of the frame with software OpenGL), and enough to read shapes.
void addLights(vtkRenderer* renderer);
/// The 3D views' background: one flat slate colour. VTK 9.1 draws a gradient background by
/// building a new textured quad (actor, mapper, texture, vertex buffers) in every renderer's
/// every clear: with everything moving that was about a tenth of the GUI thread's time, with its
/// heap growing and shrinking each frame, and a full-view pass more for the rasteriser.
void setBackground(vtkRenderer* renderer);

/// Writes a rigid pose (rotation r, translation t) into m and marks it modified.
void setPose(vtkMatrix4x4* m, const Mat3& r, const Vec3& t);
/// Maps the unit cylinder (z in [0, 1], radius 1) onto the segment a -> b with the given radius.
void setSegment(vtkMatrix4x4* m, const Vec3& a, const Vec3& b, double radius);
/// Scales a unit sphere to an axis-aligned ellipsoid with semi-axes s centred at c.
void setEllipsoid(vtkMatrix4x4* m, const Vec3& c, const Vec3& s);

/// Some rotation whose z axis is the unit vector z (x, y completed arbitrarily but stably).
Mat3 frameWithZ(const Vec3& z);

} // namespace ns::ui::scene
