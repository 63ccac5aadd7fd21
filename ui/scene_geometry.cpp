#include "ui/scene_geometry.hpp"

#include <algorithm>
#include <cmath>
#include <vtkActor.h>
#include <vtkActorCollection.h>
#include <vtkAppendPolyData.h>
#include <vtkCellArray.h>
#include <vtkCubeSource.h>
#include <vtkLight.h>
#include <vtkMapper.h>
#include <vtkMatrix4x4.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkPolyDataNormals.h>
#include <vtkProperty.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>

namespace ns::ui::scene {

namespace {

vtkSmartPointer<vtkPolyData> withNormals(vtkPolyData* data, double featureAngleDeg = 50.0)
{
    auto normals = vtkSmartPointer<vtkPolyDataNormals>::New();
    normals->SetInputData(data);
    normals->SetFeatureAngle(featureAngleDeg);
    normals->SplittingOn();
    normals->ConsistencyOn();
    normals->AutoOrientNormalsOff();
    normals->Update();
    vtkSmartPointer<vtkPolyData> out = normals->GetOutput();
    return out;
}

/// A closed tube: rings of `segments` points around each centre-line point, with end caps.
vtkSmartPointer<vtkPolyData> tubeAlong(const std::vector<Vec3>& line, double radius, int segments)
{
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto polys = vtkSmartPointer<vtkCellArray>::New();
    const int n = static_cast<int>(line.size());
    Vec3 normal = Vec3::Zero();
    for (int i = 0; i < n; ++i) {
        const Vec3 tangent = (i + 1 < n ? line[i + 1] - line[i] : line[i] - line[i - 1]).normalized();
        if (i == 0) {
            normal = frameWithZ(tangent).col(0);
        } else {
            normal = (normal - normal.dot(tangent) * tangent).normalized(); // parallel transport
        }
        const Vec3 binormal = tangent.cross(normal);
        for (int k = 0; k < segments; ++k) {
            const double a = 2.0 * kPi * k / segments;
            const Vec3 p = line[i] + radius * (std::cos(a) * normal + std::sin(a) * binormal);
            points->InsertNextPoint(p.x(), p.y(), p.z());
        }
    }
    for (int i = 0; i + 1 < n; ++i) {
        for (int k = 0; k < segments; ++k) {
            const vtkIdType q[4] = {i * segments + k, i * segments + (k + 1) % segments,
                                    (i + 1) * segments + (k + 1) % segments, (i + 1) * segments + k};
            polys->InsertNextCell(4, q);
        }
    }
    // End caps as fans around a centre point.
    for (int end = 0; end < 2; ++end) {
        const int ring = end == 0 ? 0 : n - 1;
        const vtkIdType centre = points->InsertNextPoint(line[ring].x(), line[ring].y(), line[ring].z());
        for (int k = 0; k < segments; ++k) {
            vtkIdType a = ring * segments + k, b = ring * segments + (k + 1) % segments;
            if (end == 0) std::swap(a, b);
            const vtkIdType tri[3] = {centre, a, b};
            polys->InsertNextCell(3, tri);
        }
    }
    auto data = vtkSmartPointer<vtkPolyData>::New();
    data->SetPoints(points);
    data->SetPolys(polys);
    return withNormals(data, 60.0);
}

} // namespace

int segmentsFor(double radiusMm, double mmPerPixel)
{
    constexpr int kFewest = 8, kMost = 64;
    const double sag = 0.5 * mmPerPixel;
    if (!(radiusMm > sag) || !(mmPerPixel > 0)) return kFewest;
    // r (1 - cos(pi / N)) <= sag  <=>  N >= pi / acos(1 - sag / r)
    const double n = kPi / std::acos(1.0 - sag / radiusMm);
    const int even = 2 * static_cast<int>(std::ceil(n / 2.0 - 1e-9));
    return std::clamp(even, kFewest, kMost);
}

std::size_t triangleCount(vtkRenderer* renderer)
{
    std::size_t n = 0;
    vtkActorCollection* actors = renderer->GetActors();
    actors->InitTraversal();
    while (vtkActor* a = actors->GetNextActor()) {
        if (!a->GetVisibility()) continue;
        auto* data = vtkPolyData::SafeDownCast(a->GetMapper() ? a->GetMapper()->GetInput() : nullptr);
        if (!data) continue;
        vtkCellArray* polys = data->GetPolys();
        for (vtkIdType c = 0; c < polys->GetNumberOfCells(); ++c)
            n += static_cast<std::size_t>(std::max<vtkIdType>(0, polys->GetCellSize(c) - 2));
        vtkCellArray* strips = data->GetStrips();
        for (vtkIdType c = 0; c < strips->GetNumberOfCells(); ++c)
            n += static_cast<std::size_t>(std::max<vtkIdType>(0, strips->GetCellSize(c) - 2));
    }
    return n;
}

Mat3 frameWithZ(const Vec3& zIn)
{
    const Vec3 z = zIn.normalized();
    const Vec3 helper = std::abs(z.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    const Vec3 x = (helper - helper.dot(z) * z).normalized();
    Mat3 r;
    r.col(0) = x;
    r.col(1) = z.cross(x);
    r.col(2) = z;
    return r;
}

vtkSmartPointer<vtkPolyData> annulus(double innerRadius, double outerRadius, double thickness, int segments)
{
    auto points = vtkSmartPointer<vtkPoints>::New();
    auto polys = vtkSmartPointer<vtkCellArray>::New();
    const double h = thickness / 2;
    // Per segment: inner-bottom, outer-bottom, outer-top, inner-top.
    for (int k = 0; k < segments; ++k) {
        const double a = 2.0 * kPi * k / segments;
        const double c = std::cos(a), s = std::sin(a);
        points->InsertNextPoint(innerRadius * c, innerRadius * s, -h);
        points->InsertNextPoint(outerRadius * c, outerRadius * s, -h);
        points->InsertNextPoint(outerRadius * c, outerRadius * s, h);
        points->InsertNextPoint(innerRadius * c, innerRadius * s, h);
    }
    for (int k = 0; k < segments; ++k) {
        const vtkIdType i = 4 * k, j = 4 * ((k + 1) % segments);
        const vtkIdType top[4] = {i + 3, i + 2, j + 2, j + 3};
        const vtkIdType bottom[4] = {i + 0, j + 0, j + 1, i + 1};
        const vtkIdType outer[4] = {i + 1, j + 1, j + 2, i + 2};
        const vtkIdType inner[4] = {i + 0, i + 3, j + 3, j + 0};
        polys->InsertNextCell(4, top);
        polys->InsertNextCell(4, bottom);
        polys->InsertNextCell(4, outer);
        polys->InsertNextCell(4, inner);
    }
    auto data = vtkSmartPointer<vtkPolyData>::New();
    data->SetPoints(points);
    data->SetPolys(polys);
    return withNormals(data);
}

vtkSmartPointer<vtkPolyData> cylinderZ(double radius, double z0, double z1, int segments)
{
    return tubeAlong({Vec3(0, 0, z0), Vec3(0, 0, z1)}, radius, segments);
}

vtkSmartPointer<vtkPolyData> unitCylinderZ(int segments)
{
    return cylinderZ(1.0, 0.0, 1.0, segments);
}

vtkSmartPointer<vtkPolyData> cylinderBetween(const Vec3& a, const Vec3& b, double radius, int segments)
{
    return tubeAlong({a, b}, radius, segments);
}

vtkSmartPointer<vtkPolyData> sphere(const Vec3& centre, double radius, int resolution)
{
    auto source = vtkSmartPointer<vtkSphereSource>::New();
    source->SetCenter(centre.x(), centre.y(), centre.z());
    source->SetRadius(radius);
    source->SetThetaResolution(resolution * 2);
    source->SetPhiResolution(resolution);
    source->Update();
    vtkSmartPointer<vtkPolyData> out = source->GetOutput();
    return out;
}

vtkSmartPointer<vtkPolyData> arcTube(const Vec3& from, const Vec3& to, double angle, double sphereRadius,
                                     double tubeRadius, int segments, double mmPerPixel)
{
    const Vec3 u = from.normalized();
    Vec3 v = to - to.dot(u) * u; // the great circle's second direction
    v = v.norm() > 1e-9 ? v.normalized() : frameWithZ(u).col(0);
    std::vector<Vec3> line;
    // A chord of angle a sags R (1 - cos(a / 2)): the same rule as around a round part.
    const double step = mmPerPixel > 0 ? 2.0 * kPi / segmentsFor(sphereRadius, mmPerPixel) : deg2rad(3.0);
    const int n = std::max(2, static_cast<int>(std::ceil(std::abs(angle) / step)) + 1);
    line.reserve(static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
        const double a = angle * i / (n - 1);
        line.push_back(sphereRadius * (std::cos(a) * u + std::sin(a) * v));
    }
    return tubeAlong(line, tubeRadius, segments);
}

vtkSmartPointer<vtkPolyData> tube(const std::vector<Vec3>& line, double radius, int segments)
{
    return tubeAlong(line, radius, segments);
}

vtkSmartPointer<vtkPolyData> circleTube(const Vec3& centre, const Vec3& normal, double radius, double tubeRadius,
                                        int segments, int tubeSegments)
{
    const Mat3 f = frameWithZ(normal);
    std::vector<Vec3> line;
    for (int i = 0; i <= segments; ++i) {
        const double a = 2.0 * kPi * i / segments;
        line.push_back(centre + radius * (std::cos(a) * f.col(0) + std::sin(a) * f.col(1)));
    }
    return tubeAlong(line, tubeRadius, tubeSegments);
}

vtkSmartPointer<vtkPolyData> box(const Vec3& lo, const Vec3& hi)
{
    auto source = vtkSmartPointer<vtkCubeSource>::New();
    source->SetBounds(lo.x(), hi.x(), lo.y(), hi.y(), lo.z(), hi.z());
    source->Update();
    vtkSmartPointer<vtkPolyData> out = source->GetOutput();
    return out;
}

vtkSmartPointer<vtkPolyData> merge(std::initializer_list<vtkSmartPointer<vtkPolyData>> parts)
{
    auto append = vtkSmartPointer<vtkAppendPolyData>::New();
    for (const auto& p : parts)
        append->AddInputData(p);
    append->Update();
    vtkSmartPointer<vtkPolyData> out = append->GetOutput();
    return out;
}

vtkSmartPointer<vtkActor> makeActor(vtkPolyData* data, const Vec3& rgb, double opacity)
{
    auto mapper = vtkSmartPointer<vtkPolyDataMapper>::New();
    mapper->SetInputData(data);
    auto actor = vtkSmartPointer<vtkActor>::New();
    actor->SetMapper(mapper);
    actor->GetProperty()->SetColor(rgb.x(), rgb.y(), rgb.z());
    actor->GetProperty()->SetOpacity(opacity);
    actor->GetProperty()->SetSpecular(0.25);
    // With a single headlight, faces seen at a grazing angle (the plates' and the phantom's tops
    // from the default camera) would be nearly black: some ambient light keeps them readable.
    actor->GetProperty()->SetAmbient(0.22);
    actor->GetProperty()->SetDiffuse(0.85);
    actor->GetProperty()->SetSpecularPower(30);
    auto m = vtkSmartPointer<vtkMatrix4x4>::New();
    actor->SetUserMatrix(m);
    return actor;
}

void addLights(vtkRenderer* renderer)
{
    // One headlight: VTK then uses its simplest lighting shader (light complexity 1), which with
    // software OpenGL costs about a fifth less per frame than a headlight plus a scene light.
    auto head = vtkSmartPointer<vtkLight>::New();
    head->SetLightTypeToHeadlight();
    head->SetIntensity(1.0);
    renderer->AddLight(head);
}

void setBackground(vtkRenderer* renderer)
{
    renderer->GradientBackgroundOff();
    renderer->SetBackground(0.17, 0.19, 0.23); // the middle of the former gradient, a little darker
}

void setPose(vtkMatrix4x4* m, const Mat3& r, const Vec3& t)
{
    for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j)
            m->SetElement(i, j, r(i, j));
        m->SetElement(i, 3, t[i]);
        m->SetElement(3, i, 0.0);
    }
    m->SetElement(3, 3, 1.0);
    m->Modified();
}

void setSegment(vtkMatrix4x4* m, const Vec3& a, const Vec3& b, double radius)
{
    const Vec3 d = b - a;
    const double length = d.norm();
    const Mat3 f = frameWithZ(length > 1e-12 ? Vec3(d / length) : Vec3::UnitZ());
    Mat3 s;
    s.col(0) = f.col(0) * radius;
    s.col(1) = f.col(1) * radius;
    s.col(2) = f.col(2) * length;
    setPose(m, s, a);
}

void setEllipsoid(vtkMatrix4x4* m, const Vec3& c, const Vec3& s)
{
    setPose(m, s.asDiagonal(), c);
}

} // namespace ns::ui::scene
