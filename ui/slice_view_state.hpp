#pragma once
// What the image views (ui/slice_view) draw: plain data filled by the application layer. The
// volume is in LPS (core/imaging), the plan, the needle and the critical structure in the robot's
// (the slave's base) frame, mapped onto the image through the registration. SI units (m, rad);
// Hounsfield units for the grey values.
#include "core/imaging/registration.hpp"
#include "core/imaging/volume.hpp"
#include "core/kinematics/rotations.hpp"

#include <array>
#include <cstdint>
#include <memory>

namespace ns::ui {

/// The six views: the patient's three orthogonal planes and the three planes along the needle.
enum class SliceOrientation : std::uint8_t {
    Axial,            ///< normal to LPS z (superior); the patient's left on the right, anterior up
    Sagittal,         ///< normal to LPS x (left); posterior on the right, superior up
    Coronal,          ///< normal to LPS y (posterior); the patient's left on the right, superior up
    NeedleInPlane,    ///< through the needle's axis and the robot's x (the needle vertical, skin up)
    NeedleOrthogonal, ///< through the needle's axis at 90 deg to NeedleInPlane
    NeedleTransverse  ///< normal to the needle's axis, through the tip
};
constexpr int kSliceOrientationCount = 6;
constexpr std::array<SliceOrientation, kSliceOrientationCount> kSliceOrientations{
    SliceOrientation::Axial,         SliceOrientation::Sagittal,         SliceOrientation::Coronal,
    SliceOrientation::NeedleInPlane, SliceOrientation::NeedleOrthogonal, SliceOrientation::NeedleTransverse};

/// The patient's planes (picking is offered there).
constexpr bool isOrthogonal(SliceOrientation o)
{
    return o == SliceOrientation::Axial || o == SliceOrientation::Sagittal || o == SliceOrientation::Coronal;
}
/// "Axial", "Sagittal", "Coronal", "Needle in plane", "Needle at 90 deg", "Transverse at tip".
const char* sliceOrientationName(SliceOrientation o);

/// Grey mapping: HU level - window / 2 is black, level + window / 2 white, linear between.
struct WindowLevel {
    double window = 400; ///< HU, > 0
    double level = 40;   ///< HU
    bool operator==(const WindowLevel&) const = default;
};
struct WindowLevelPreset {
    const char* name;
    WindowLevel windowLevel;
};
/// CT soft tissue 400/40 (the default, first), lung 1500/-600, bone 2000/400, brain 80/40.
constexpr std::array<WindowLevelPreset, 4> kWindowLevelPresets{
    {{"CT soft tissue", {400, 40}}, {"CT lung", {1500, -600}}, {"CT bone", {2000, 400}}, {"CT brain", {80, 40}}}};
/// The grey (0..255) a value shows with wl: clamp((hu - (level - window / 2)) / window, 0, 1) * 255.
double greyOf(double hu, const WindowLevel& wl);

/// A capsule: the points within `radius` of the segment from..to (the critical structure).
struct CapsuleOverlay {
    Vec3 from = Vec3::Zero(), to = Vec3::Zero(); ///< m
    double radius = 0;                           ///< m
};

/// Everything the image views show.
struct ImageViewState {
    std::shared_ptr<const imaging::Volume> volume; ///< null: no image loaded (the views say so)
    /// The registration, image (LPS) to robot; without one (registered false) nothing in robot
    /// coordinates is drawn and the needle planes are not available.
    imaging::RigidTransform imageToRobot{};
    bool registered = false;

    bool planSet = false;               ///< the planned path entry -> target is drawn
    Vec3 entry = Vec3::Zero();          ///< m, robot frame
    Vec3 target = Vec3::Zero();         ///< m, robot frame
    bool needleKnown = false;           ///< the needle, its tip and the needle planes
    Vec3 rcm = Vec3::Zero();            ///< m, robot frame: where the needle's axis enters (the RCM)
    Vec3 needleAxis = Vec3::UnitZ();    ///< unit, robot frame, from the tip back out of the body
    double needleDepth = 0;             ///< m past the RCM; the tip is rcm - needleDepth * needleAxis
    bool hasCriticalStructure = false;  ///< the vessel, intersected with each plane
    CapsuleOverlay criticalStructure{}; ///< m, robot frame
    Vec3 needleTip() const { return rcm - needleDepth * needleAxis; }
};

} // namespace ns::ui
