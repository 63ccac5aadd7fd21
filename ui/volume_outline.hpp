#pragma once
// The registered volume in the slave's 3D view (issue 12): the outline of the image's box and the
// outlines of the three patient's slices shown (their resliced fields: axial red, sagittal yellow,
// coronal green, as in 3D Slicer), in the robot's frame through the registration. Scene units mm.
#include "ui/slice_geometry.hpp"

#include <array>
#include <vtkSmartPointer.h>

class vtkActor;
class vtkPoints;
class vtkPolyData;
class vtkRenderer;

namespace ns::ui {

class VolumeOutline {
public:
    VolumeOutline();
    ~VolumeOutline();
    VolumeOutline(const VolumeOutline&) = delete;
    VolumeOutline& operator=(const VolumeOutline&) = delete;

    /// Adds both actors (box and slices) to a renderer (the slave scene's).
    void addTo(vtkRenderer* renderer);
    /// The volume's box through the registration; hidden without a volume or a registration.
    void setVolume(const imaging::Volume* volume, const imaging::RigidTransform& imageToRobot, bool registered);
    /// The patient's slices shown (axial, sagittal, coronal): their planes and fields (LPS).
    void setSlices(const std::array<SlicePlane, 3>& planes, const std::array<SliceField, 3>& fields);

    vtkActor* boxActor() const;
    vtkActor* slicesActor() const;
    /// The box's corners in the robot frame (mm), in volumeCorners' order (for tests).
    const std::array<Vec3, 8>& cornersMm() const { return corners_; }

private:
    vtkSmartPointer<vtkActor> box_, slices_;
    vtkSmartPointer<vtkPolyData> boxData_, slicesData_;
    imaging::RigidTransform imageToRobot_{};
    std::array<Vec3, 8> corners_{};
    bool visible_ = false;
};

} // namespace ns::ui
