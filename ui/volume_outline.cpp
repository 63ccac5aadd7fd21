#include "ui/volume_outline.hpp"

#include <vtkActor.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkUnsignedCharArray.h>

namespace ns::ui {

namespace {
constexpr double kMm = 1e3;

vtkSmartPointer<vtkActor> lineActor(vtkPolyData* data, double width)
{
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(data);
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    actor->GetProperty()->SetLighting(false);
    actor->GetProperty()->SetLineWidth(width);
    actor->SetVisibility(false);
    return actor;
}
} // namespace

VolumeOutline::VolumeOutline()
{
    boxData_ = vtkSmartPointer<vtkPolyData>::New();
    slicesData_ = vtkSmartPointer<vtkPolyData>::New();
    box_ = lineActor(boxData_, 1.5);
    box_->GetProperty()->SetColor(0.85, 0.85, 0.90);
    slices_ = lineActor(slicesData_, 1.5);
}

VolumeOutline::~VolumeOutline() = default;

void VolumeOutline::addTo(vtkRenderer* renderer)
{
    renderer->AddActor(box_);
    renderer->AddActor(slices_);
}

vtkActor* VolumeOutline::boxActor() const
{
    return box_.Get();
}

vtkActor* VolumeOutline::slicesActor() const
{
    return slices_.Get();
}

void VolumeOutline::setVolume(const imaging::Volume* volume, const imaging::RigidTransform& imageToRobot,
                              bool registered)
{
    visible_ = volume != nullptr && registered;
    imageToRobot_ = imageToRobot;
    box_->SetVisibility(visible_);
    if (!visible_) {
        slices_->SetVisibility(false);
        return;
    }
    const std::array<Vec3, 8> lps = volumeCorners(*volume);
    auto points = vtkSmartPointer<vtkPoints>::New();
    for (std::size_t n = 0; n < 8; ++n) {
        corners_[n] = imageToRobot.apply(lps[n]) * kMm;
        points->InsertNextPoint(corners_[n].data());
    }
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    // The 12 edges: corners whose indices differ in one bit (one of i, j, k).
    for (vtkIdType a = 0; a < 8; ++a) {
        for (vtkIdType bit = 1; bit < 8; bit <<= 1) {
            if (a & bit) continue;
            const vtkIdType edge[2] = {a, a | bit};
            lines->InsertNextCell(2, edge);
        }
    }
    boxData_->SetPoints(points);
    boxData_->SetLines(lines);
    boxData_->Modified();
}

void VolumeOutline::setSlices(const std::array<SlicePlane, 3>& planes, const std::array<SliceField, 3>& fields)
{
    if (!visible_) return;
    static constexpr unsigned char kColours[3][3] = {{230, 70, 60}, {235, 210, 60}, {80, 200, 90}};
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    auto colours = vtkSmartPointer<vtkUnsignedCharArray>::New();
    colours->SetNumberOfComponents(3);
    for (std::size_t p = 0; p < 3; ++p) {
        const SliceField& f = fields[p];
        const double a0 = f.a0 - 0.5 * f.spacing, b0 = f.b0 - 0.5 * f.spacing;
        const double a1 = a0 + f.nx * f.spacing, b1 = b0 + f.ny * f.spacing;
        const double corners[4][2] = {{a0, b0}, {a1, b0}, {a1, b1}, {a0, b1}};
        const vtkIdType first = points->GetNumberOfPoints();
        for (const auto& c : corners) {
            const Vec3 robotMm = imageToRobot_.apply(planes[p].toLps(c[0], c[1])) * kMm;
            points->InsertNextPoint(robotMm.data());
        }
        const vtkIdType loop[5] = {first, first + 1, first + 2, first + 3, first};
        lines->InsertNextCell(5, loop);
        colours->InsertNextTypedTuple(kColours[p]);
    }
    slicesData_->SetPoints(points);
    slicesData_->SetLines(lines);
    slicesData_->GetCellData()->SetScalars(colours);
    slicesData_->Modified();
    slices_->SetVisibility(true);
}

} // namespace ns::ui
