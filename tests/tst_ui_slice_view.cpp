// The image views (ui/slice_view, issue 12) under Xvfb: the planes and the reslicing matrix, the
// phantom's rotated CT resliced so that each bead shows its HU where it is in LPS on every patient
// plane, the needle's planes containing a tilted needle (and the bead its tip sits in), window and
// level mapping grey values as computed, a click giving the LPS point under it, scrolling by one
// voxel. Expected values come from the volume itself (trilinear sampling here), not from VTK.
#include "app/console/console_controller.hpp"
#include "app/console/console_stack.hpp"
#include "app/window/fiducial_registration.hpp"
#include "app/window/image_guidance.hpp"
#include "core/config/config_paths.hpp"
#include "core/config/control_config.hpp"
#include "core/imaging/nrrd_io.hpp"
#include "core/planning/plan_check.hpp"
#include "core/planning/segment_geometry.hpp"
#include "hardware/sim/phantom_image.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/image_views_panel.hpp"
#include "ui/main_window.hpp"
#include "ui/slice_geometry.hpp"
#include "ui/slice_view.hpp"
#include "ui/surface_format.hpp"
#include "ui/volume_outline.hpp"

#include <QApplication>
#include <QComboBox>
#include <QDockWidget>
#include <QElapsedTimer>
#include <QLabel>
#include <QPushButton>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QtTest>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <thread>
#include <vtkActor.h>

using namespace ns;
using namespace ns::ui;

namespace {

/// m, the configured clearance margin (procedure.clearance_margin_mm).
double phantomMargin(const Json& config)
{
    return ControlConfig::fromJson(config).procedure.steps.clearanceMargin;
}

const imaging::Volume& phantomCt()
{
    static const auto ct = std::make_shared<imaging::Volume>(sim::makePhantomCt(sim::PhantomParams::defaults()));
    return *ct;
}

std::shared_ptr<const imaging::Volume> phantomCtPtr()
{
    static const std::shared_ptr<const imaging::Volume> p(&phantomCt(), [](const imaging::Volume*) {});
    return p;
}

/// Trilinear value of the volume at an LPS point (voxels outside clamp to the edge).
double sampleHu(const imaging::Volume& v, const Vec3& lps)
{
    const Vec3 ijk = v.lpsToIjk(lps);
    int i0[3];
    double f[3];
    for (int a = 0; a < 3; ++a) {
        const double c = std::clamp(ijk[a], 0.0, v.dims[static_cast<std::size_t>(a)] - 1.0);
        i0[a] = std::min(static_cast<int>(std::floor(c)), v.dims[static_cast<std::size_t>(a)] - 2);
        f[a] = c - i0[a];
    }
    double sum = 0;
    for (int n = 0; n < 8; ++n) {
        const int di = n & 1, dj = (n >> 1) & 1, dk = (n >> 2) & 1;
        const double w = (di ? f[0] : 1 - f[0]) * (dj ? f[1] : 1 - f[1]) * (dk ? f[2] : 1 - f[2]);
        sum += w * v.at(i0[0] + di, i0[1] + dj, i0[2] + dk);
    }
    return sum;
}

Vec3 beadLps(int n)
{
    return sim::phantomRobotToImage().apply(
        sim::PhantomParams::defaults().features.beads[static_cast<std::size_t>(n)].centre);
}

ImageViewState phantomState()
{
    ImageViewState s;
    s.volume = phantomCtPtr();
    s.imageToRobot = sim::phantomRobotToImage().inverse();
    s.registered = true;
    return s;
}

int grey(const QImage& img, QPointF p)
{
    return qGray(img.pixel(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y()))));
}

struct Shown {
    SliceView view;
    explicit Shown(SliceOrientation o) : view(o)
    {
        view.resize(480, 420);
        view.show();
    }
    bool ready()
    {
        if (!QTest::qWaitForWindowExposed(&view)) return false;
        view.grabImage();
        return view.isReady();
    }
};

/// The LPS point of the resliced pixel a widget position shows (the image is drawn with nearest
/// neighbour: the field's pixel centre nearest to the position's plane point).
Vec3 shownLps(const SliceView& view, QPointF pos)
{
    pos = QPointF(std::lround(pos.x()), std::lround(pos.y())); // the pixel grey() reads
    const SliceField& f = view.field();
    const Vec3 abc = view.plane().toPlane(*view.lpsAt(pos));
    const double a = f.a0 + std::round((abc.x() - f.a0) / f.spacing) * f.spacing;
    const double b = f.b0 + std::round((abc.y() - f.b0) / f.spacing) * f.spacing;
    return view.plane().toLps(a, b);
}

/// Mean grey of a (2r+1)^2 patch of the grab and the mean of the greys its pixels' volume values
/// should map to with wl.
std::pair<double, double> patchGreys(SliceView& view, const QImage& img, QPointF c, int r, const WindowLevel& wl)
{
    double shown = 0, expected = 0;
    int n = 0;
    for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
            const QPointF p(std::lround(c.x()) + dx, std::lround(c.y()) + dy);
            shown += grey(img, p);
            expected += greyOf(sampleHu(phantomCt(), shownLps(view, p)), wl);
            ++n;
        }
    }
    return {shown / n, expected / n};
}

} // namespace

class TestUiSliceView : public QObject {
    Q_OBJECT
private slots:
    void resliceAxesMapPlanePointsToVoxels()
    {
        const imaging::Volume& v = phantomCt();
        const Vec3 p = volumeCentre(v) + Vec3(0.004, -0.007, 0.002);
        for (SliceOrientation o : kSliceOrientations) {
            if (!isOrthogonal(o)) continue;
            const SlicePlane plane = orthogonalPlane(o, volumeCentre(v));
            QCOMPARE(plane.u.dot(plane.v), 0.0);
            QVERIFY(std::abs(plane.normal()[scrollAxis(o)]) == 1.0);
            const Vec3 abc = plane.toPlane(p);
            const Eigen::Vector4d in = resliceAxes(v, plane) * Eigen::Vector4d(abc.x(), abc.y(), abc.z(), 1);
            const Vec3 expected = v.lpsToIjk(p).cwiseProduct(v.spacing) * 1e3; // mm in VTK's input
            QVERIFY2((in.head<3>() - expected).norm() < 1e-9, sliceOrientationName(o));
            QVERIFY((plane.toLps(abc.x(), abc.y(), abc.z()) - p).norm() < 1e-12);
        }
        // Radiological orientation: axial with the patient's left on the right and anterior up.
        const SlicePlane axial = orthogonalPlane(SliceOrientation::Axial, Vec3::Zero());
        QCOMPARE(axial.u, Vec3(1, 0, 0));
        QCOMPARE(axial.v, Vec3(0, -1, 0));
    }

    void scrollStepIsOneVoxel()
    {
        // The phantom's CT: i along the robot's x (L), j along y (S), k along z (A); 0.5, 0.5, 1 mm.
        const imaging::Volume& v = phantomCt();
        QCOMPARE(scrollStep(v, SliceOrientation::Axial), v.spacing[1]);
        QCOMPARE(scrollStep(v, SliceOrientation::Sagittal), v.spacing[0]);
        QCOMPARE(scrollStep(v, SliceOrientation::Coronal), v.spacing[2]);
        QCOMPARE(v.spacing[2], 1e-3);
    }

    void capsuleSectionLiesOnTheSurface()
    {
        const CapsuleOverlay c{Vec3(0.01, -0.02, 0.003), Vec3(0.012, 0.03, -0.004), 1.5e-3};
        const SlicePlane plane = orthogonalPlane(SliceOrientation::Axial, Vec3(0, 0, 0.001));
        const auto section = capsuleSection(c, plane);
        QCOMPARE(section.size(), std::size_t{64});
        for (const auto& q : section) {
            const double d = sim::distanceToSegment(plane.toLps(q.x(), q.y()), c.from, c.to);
            QVERIFY2(std::abs(d - c.radius) < 1e-8, qPrintable(QString::number(d)));
        }
        // A plane beyond the capsule's end cuts nothing.
        QVERIFY(capsuleSection(c, orthogonalPlane(SliceOrientation::Coronal, Vec3(0, 0.04, 0))).empty());
    }

    void needlePlanesContainATiltedNeedle()
    {
        const Vec3 axis = eulerXyz(Vec3(0.20, -0.15, 0.10)).col(2);
        const Vec3 rcm(0.001, -0.002, 0), tip = rcm - 0.03 * axis;
        const imaging::RigidTransform reg = sim::phantomRobotToImage().inverse();
        const imaging::RigidTransform toLps = sim::phantomRobotToImage();
        const Vec3 centre = rcm - 0.04 * axis;
        std::array<Vec3, 3> normals;
        for (int n = 0; n < 3; ++n) {
            const auto o = static_cast<SliceOrientation>(static_cast<int>(SliceOrientation::NeedleInPlane) + n);
            const SlicePlane p = toImage(needlePlaneRobot(o, axis, centre, tip), reg);
            normals[static_cast<std::size_t>(n)] = p.normal();
            QVERIFY(std::abs(p.u.norm() - 1) < 1e-12 && std::abs(p.u.dot(p.v)) < 1e-12);
            if (o == SliceOrientation::NeedleTransverse) {
                QVERIFY(std::abs(std::abs(p.normal().dot(toLps.rotation * axis)) - 1) < 1e-12);
                QVERIFY(p.toPlane(toLps.apply(tip)).norm() < 1e-9);
            } else {
                QVERIFY(std::abs(p.toPlane(toLps.apply(tip)).z()) < 1e-9);
                QVERIFY(std::abs(p.toPlane(toLps.apply(rcm)).z()) < 1e-9);
                // The needle is vertical on screen, out of the body upwards.
                QVERIFY((p.v - toLps.rotation * axis).norm() < 1e-12);
            }
        }
        QVERIFY(std::abs(normals[0].dot(normals[1])) < 1e-12);
        QVERIFY(std::abs(normals[0].dot(normals[2])) < 1e-12);
    }

    void noImageNoSlice()
    {
        Shown s(SliceOrientation::Axial);
        QVERIFY(s.ready());
        QVERIFY(!s.view.showsImage());
        QVERIFY(!s.view.lpsAt(QPointF(100, 100)));
        Shown n(SliceOrientation::NeedleInPlane);
        ImageViewState state = phantomState();
        state.registered = false;
        state.needleKnown = true;
        n.view.setState(state);
        QVERIFY(!n.view.showsImage()); // the needle's planes need the registration
    }

    void patientPlanesShowEachBeadWhereItIs()
    {
        // A window wide enough not to saturate the beads (2500 HU): grey 234 at their centres.
        const WindowLevel wide{6000, 0};
        for (SliceOrientation o : {SliceOrientation::Axial, SliceOrientation::Sagittal, SliceOrientation::Coronal}) {
            Shown s(o);
            s.view.setState(phantomState());
            s.view.setOverlaysVisible(false);
            s.view.setWindowLevel(wide);
            QVERIFY(s.ready());
            QVERIFY(s.view.showsImage());
            for (int b = 0; b < sim::PhantomParams::defaults().features.beadCount; ++b) {
                const Vec3 lps = beadLps(b);
                s.view.showPoint(lps);
                QCOMPARE(s.view.slicePosition(), lps[scrollAxis(o)]);
                const QImage img = s.view.grabImage();
                const QPointF at = s.view.positionOf(lps);
                const double expected = greyOf(sampleHu(phantomCt(), shownLps(s.view, at)), wide);
                QVERIFY2(expected > 225, qPrintable(QString::number(expected)));
                QVERIFY2(std::abs(grey(img, at) - expected) <= 3,
                         qPrintable(QStringLiteral("%1 bead %2 at (%3, %4): grey %5, expected %6")
                                        .arg(sliceOrientationName(o))
                                        .arg(b)
                                        .arg(at.x())
                                        .arg(at.y())
                                        .arg(grey(img, at))
                                        .arg(expected)));
                // 4 mm beside it (the bead's radius is 1.5 mm) the picture shows what the volume holds there.
                const QPointF beside = s.view.positionOf(lps + 0.004 * s.view.plane().u);
                const auto [shown, want] = patchGreys(s.view, img, beside, 1, wide);
                QVERIFY2(std::abs(shown - want) <= 1.5 && want < 160,
                         qPrintable(QStringLiteral("beside bead %1: %2 vs %3").arg(b).arg(shown).arg(want)));
            }
        }
    }

    void windowLevelMapsGreysAsComputed()
    {
        Shown s(SliceOrientation::Axial);
        s.view.setState(phantomState());
        s.view.setOverlaysVisible(false);
        QVERIFY(s.ready());
        QCOMPARE(s.view.windowLevel(), (WindowLevel{400, 40})); // CT soft tissue by default
        // Gelatin, away from the beads, the vessel and the almond.
        const Vec3 gel = sim::phantomRobotToImage().apply(Vec3(-0.035, 0.035, -0.020));
        s.view.showPoint(gel);
        int changes = 0;
        connect(&s.view, &SliceView::windowLevelChanged, this, [&](const WindowLevel&) { ++changes; });
        for (const WindowLevel wl : {WindowLevel{400, 40}, WindowLevel{200, 50}, WindowLevel{80, 40}}) {
            s.view.setWindowLevel(wl);
            const QImage img = s.view.grabImage();
            const auto [shown, want] = patchGreys(s.view, img, s.view.positionOf(gel), 3, wl);
            QVERIFY2(
                std::abs(shown - want) <= 1.5,
                qPrintable(QStringLiteral("W %1 L %2: %3 vs %4").arg(wl.window).arg(wl.level).arg(shown).arg(want)));
            QVERIFY(want > 60 && want < 200); // on the ramp, not clipped
        }
        QCOMPARE(changes, 2);
        // Keys: 2 is the lung preset, Shift+Left narrows the window (Left alone moves the crosshair).
        s.view.setFocus();
        QTest::keyClick(&s.view, Qt::Key_2);
        QCOMPARE(s.view.windowLevel(), kWindowLevelPresets[1].windowLevel);
        QTest::keyClick(&s.view, Qt::Key_Left);
        QCOMPARE(s.view.windowLevel(), kWindowLevelPresets[1].windowLevel);
        QTest::keyClick(&s.view, Qt::Key_Left, Qt::ShiftModifier);
        QCOMPARE(s.view.windowLevel().window, kWindowLevelPresets[1].windowLevel.window / 1.25);
        QCOMPARE(s.view.windowLevelText(), QStringLiteral("W 1200  L -600"));
    }

    void clickGivesTheLpsPointUnderTheMouse()
    {
        Shown s(SliceOrientation::Axial);
        s.view.setState(phantomState());
        s.view.setOverlaysVisible(false);
        QVERIFY(s.ready());
        const Vec3 lps = beadLps(2);
        s.view.showPoint(lps);
        const QImage img = s.view.grabImage();
        // Where the picture shows the bead: the centroid of its white pixels.
        const QPointF guess = s.view.positionOf(lps);
        double sx = 0, sy = 0;
        int n = 0;
        for (int y = int(guess.y()) - 20; y <= int(guess.y()) + 20; ++y) {
            for (int x = int(guess.x()) - 20; x <= int(guess.x()) + 20; ++x) {
                if (qGray(img.pixel(x, y)) >= 250) {
                    sx += x;
                    sy += y;
                    ++n;
                }
            }
        }
        QVERIFY2(n > 20, qPrintable(QString::number(n)));
        const QPoint click(static_cast<int>(std::lround(sx / n)), static_cast<int>(std::lround(sy / n)));
        std::optional<ImagePick> target, entry;
        connect(&s.view, &SliceView::targetPicked, this, [&](const ImagePick& p) { target = p; });
        connect(&s.view, &SliceView::entryPicked, this, [&](const ImagePick& p) { entry = p; });
        QTest::mouseClick(&s.view, Qt::LeftButton, {}, click);
        QVERIFY(target && !entry);
        QCOMPARE(target->lps.z(), lps.z()); // in the slice
        const double inPlane = (target->lps - lps).head<2>().norm();
        QVERIFY2(inPlane < 0.4e-3, qPrintable(QString::number(inPlane * 1e3) + " mm"));
        QVERIFY((target->ijk - phantomCt().lpsToIjk(target->lps)).norm() < 1e-9);
        QVERIFY(s.view.targetPick().has_value());
        // Shift+click: the entry; the marker layers show both.
        QTest::mouseClick(&s.view, Qt::LeftButton, Qt::ShiftModifier, click + QPoint(30, 0));
        QVERIFY(entry);
        QVERIFY(std::abs((entry->lps - target->lps).x()) > 1e-3);
        s.view.setOverlaysVisible(true);
        QVERIFY(s.view.layerActor(SliceView::kTargetPickLayer)->GetVisibility());
        QVERIFY(s.view.layerActor(SliceView::kEntryPickLayer)->GetVisibility());
        // A click outside the volume picks nothing.
        target.reset();
        s.view.setSlicePosition(s.view.slicePosition());
        QTest::mouseClick(&s.view, Qt::LeftButton, {}, QPoint(2, 2));
        QVERIFY(!target);
    }

    void keyboardPicksLikeTheMouse()
    {
        // Arrows move the crosshair one voxel; Enter picks there, as a click at that point does.
        Shown s(SliceOrientation::Axial);
        s.view.setState(phantomState());
        QVERIFY(s.ready());
        const Vec3 lps = beadLps(1);
        s.view.showPoint(lps);
        QVERIFY(!s.view.crosshair());
        QStringList announced;
        connect(&s.view, &SliceView::crosshairMoved, this, [&](const QString& t) { announced << t; });
        QFocusEvent tabbedIn(QEvent::FocusIn, Qt::TabFocusReason); // no window manager to activate the window
        QApplication::sendEvent(&s.view, &tabbedIn);
        QVERIFY(s.view.crosshair()); // shown in the middle of the slice on focus
        QCOMPARE(announced.size(), 1);
        QVERIFY(announced.last().startsWith(QStringLiteral("Axial crosshair: LPS (")));
        QVERIFY(announced.last().contains(QStringLiteral("robot (")));
        const Vec3 start = *s.view.crosshair();
        const double step = phantomCt().spacing.minCoeff();
        QTest::keyClick(&s.view, Qt::Key_Right);
        QTest::keyClick(&s.view, Qt::Key_Right);
        QTest::keyClick(&s.view, Qt::Key_Up);
        const Vec3 moved = *s.view.crosshair();
        const Vec3 du = s.view.plane().u, dv = s.view.plane().v;
        QVERIFY((moved - (start + 2 * step * du + step * dv)).norm() < 1e-12);
        QCOMPARE(announced.size(), 4);
        // Walk to the bead by keys (the presses a person counts from the readout), then Enter.
        const Vec3 d = lps - moved;
        const int right = static_cast<int>(std::lround(d.dot(du) / step)),
                  up = static_cast<int>(std::lround(d.dot(dv) / step));
        for (int i = 0; i < std::abs(right); ++i)
            QTest::keyClick(&s.view, right > 0 ? Qt::Key_Right : Qt::Key_Left);
        for (int i = 0; i < std::abs(up); ++i)
            QTest::keyClick(&s.view, up > 0 ? Qt::Key_Up : Qt::Key_Down);
        QVERIFY(((*s.view.crosshair() - lps).head<2>()).norm() < step);
        // On the bead: the readout says so (2500 HU, noise and partial volume aside).
        const QString readout = s.view.crosshairText();
        const QRegularExpressionMatch m = QRegularExpression(QStringLiteral(", (-?[0-9]+) HU")).match(readout);
        QVERIFY2(m.hasMatch(), qPrintable(readout));
        const int hu = m.captured(1).toInt();
        QVERIFY2(hu > 1500, qPrintable(readout));
        std::optional<ImagePick> target, entry, clicked;
        connect(&s.view, &SliceView::targetPicked, this, [&](const ImagePick& p) { target = p; });
        connect(&s.view, &SliceView::entryPicked, this, [&](const ImagePick& p) { entry = p; });
        QTest::keyClick(&s.view, Qt::Key_Return);
        QVERIFY(target && !entry);
        QCOMPARE(target->lps, *s.view.crosshair());
        QVERIFY((target->lps - lps).norm() < step);
        QVERIFY(s.view.targetPick() && s.view.targetPick()->lps == target->lps);
        // The same point clicked gives the same pick (the same path).
        const ImagePick byKey = *target;
        target.reset();
        s.view.grabImage();
        QTest::mouseClick(&s.view, Qt::LeftButton, {}, s.view.positionOf(byKey.lps).toPoint());
        QVERIFY(target);
        QVERIFY2((target->lps - byKey.lps).norm() < 0.5e-3,
                 qPrintable(QString::number((target->lps - byKey.lps).norm() * 1e3)));
        // Shift+Enter: the entry. The crosshair is drawn, and kept inside the volume's field.
        QTest::keyClick(&s.view, Qt::Key_Enter, Qt::ShiftModifier);
        QVERIFY(entry);
        QVERIFY(s.view.layerActor(SliceView::kCrosshairLayer)->GetVisibility());
        for (int i = 0; i < 400; ++i)
            QTest::keyClick(&s.view, Qt::Key_Left);
        const Vec3 edge = s.view.plane().toPlane(*s.view.crosshair());
        QVERIFY(std::abs(edge.x() - s.view.field().a0) < 1e-9);
        // The needle's planes: no crosshair, Enter picks nothing.
        Shown n(SliceOrientation::NeedleInPlane);
        ImageViewState st = phantomState();
        st.needleKnown = true;
        st.needleAxis = Vec3(0, 0, 1);
        n.view.setState(st);
        QVERIFY(n.ready());
        QApplication::sendEvent(&n.view, &tabbedIn);
        QTest::keyClick(&n.view, Qt::Key_Return);
        QVERIFY(!n.view.crosshair() && !n.view.targetPick());
    }
    void scrollingMovesOneVoxel()
    {
        Shown s(SliceOrientation::Coronal);
        s.view.setState(phantomState());
        QVERIFY(s.ready());
        const double step = phantomCt().spacing[2]; // coronal: LPS y, the robot's z: k, 1 mm
        const double p0 = s.view.slicePosition();
        QWheelEvent up(QPointF(100, 100), s.view.mapToGlobal(QPointF(100, 100)), QPoint(), QPoint(0, 120), Qt::NoButton,
                       Qt::NoModifier, Qt::NoScrollPhase, false);
        QApplication::sendEvent(&s.view, &up);
        QVERIFY(std::abs(s.view.slicePosition() - (p0 + step)) < 1e-12);
        s.view.setFocus();
        QTest::keyClick(&s.view, Qt::Key_PageDown);
        QTest::keyClick(&s.view, Qt::Key_PageDown);
        QVERIFY(std::abs(s.view.slicePosition() - (p0 - step)) < 1e-12);
        QVERIFY(std::abs(s.view.plane().origin.y() - (p0 - step)) < 1e-12);
        const double p = s.view.slicePosition() * 1e3;
        const QString expected =
            QStringLiteral("Coronal  %1 %2 mm").arg(p >= 0 ? 'P' : 'A').arg(std::abs(p), 0, 'f', 1);
        QCOMPARE(s.view.positionText(), expected);
    }

    void needleViewsFollowTheNeedleIntoABead()
    {
        // The needle from the RCM straight into bead 0: its tip is in every needle plane, on the bead.
        const Vec3 bead = sim::PhantomParams::defaults().features.beads[0].centre;
        ImageViewState state = phantomState();
        state.needleKnown = true;
        state.rcm = Vec3::Zero();
        state.needleAxis = (state.rcm - bead).normalized();
        state.needleDepth = bead.norm();
        const Vec3 tipLps = sim::phantomRobotToImage().apply(state.needleTip());
        const WindowLevel wide{6000, 0};
        for (SliceOrientation o : {SliceOrientation::NeedleInPlane, SliceOrientation::NeedleOrthogonal,
                                   SliceOrientation::NeedleTransverse}) {
            Shown s(o);
            s.view.setState(state);
            s.view.setWindowLevel(wide);
            s.view.setOverlaysVisible(false);
            QVERIFY(s.ready());
            QVERIFY(s.view.showsImage());
            QVERIFY(std::abs(s.view.plane().toPlane(tipLps).z()) < 1e-9);
            QImage img = s.view.grabImage();
            const double expected = greyOf(sampleHu(phantomCt(), shownLps(s.view, s.view.positionOf(tipLps))), wide);
            QVERIFY2(std::abs(grey(img, s.view.positionOf(tipLps)) - expected) <= 3 && expected > 225,
                     sliceOrientationName(o));
            // The overlays: the needle's shaft drawn along the axis, above the tip.
            s.view.setOverlaysVisible(true);
            img = s.view.grabImage();
            if (o != SliceOrientation::NeedleTransverse) {
                const Vec3 up = sim::phantomRobotToImage().rotation * state.needleAxis;
                const QPointF onShaft = s.view.positionOf(tipLps + 0.006 * up);
                const Vec3 c = SliceView::layerColour(SliceView::kNeedleLayer);
                int hits = 0;
                for (int dx = -2; dx <= 2; ++dx) {
                    const QColor px = img.pixelColor(static_cast<int>(std::lround(onShaft.x())) + dx,
                                                     static_cast<int>(std::lround(onShaft.y())));
                    if (std::abs(px.redF() - c.x()) < 0.1 && std::abs(px.greenF() - c.y()) < 0.1 &&
                        std::abs(px.blueF() - c.z()) < 0.1)
                        ++hits;
                }
                QVERIFY2(hits > 0, sliceOrientationName(o));
                // Vertical on screen: the shaft's point straight above the tip.
                QVERIFY(std::abs(onShaft.x() - s.view.positionOf(tipLps).x()) < 0.5);
            }
            // The needle moves on: the planes follow (the tip 5 mm shallower).
            state.needleDepth -= 0.005;
            s.view.setState(state);
            QVERIFY(std::abs(s.view.plane().toPlane(sim::phantomRobotToImage().apply(state.needleTip())).z()) < 1e-9);
            state.needleDepth += 0.005;
        }
    }

    void criticalStructureIsCutByThePlane()
    {
        const sim::PhantomVessel vessel = sim::PhantomParams::defaults().features.vessel;
        ImageViewState state = phantomState();
        state.hasCriticalStructure = true;
        state.criticalStructure = {vessel.from, vessel.to, vessel.radius};
        Shown s(SliceOrientation::Axial);
        s.view.setState(state);
        QVERIFY(s.ready());
        const Vec3 mid = sim::phantomRobotToImage().apply(0.5 * (vessel.from + vessel.to));
        s.view.showPoint(mid);
        QVERIFY(s.view.layerActor(SliceView::kCriticalLayer)->GetVisibility());
        const QImage img = s.view.grabImage();
        const QPointF at = s.view.positionOf(mid);
        const Vec3 c = SliceView::layerColour(SliceView::kCriticalLayer);
        int red = 0;
        for (int dy = -12; dy <= 12; ++dy) {
            for (int dx = -12; dx <= 12; ++dx) {
                const QColor px = img.pixelColor(int(at.x()) + dx, int(at.y()) + dy);
                if (std::abs(px.redF() - c.x()) < 0.1 && std::abs(px.greenF() - c.y()) < 0.1) ++red;
            }
        }
        QVERIFY2(red > 10, qPrintable(QString::number(red)));
        // Far from the vessel's slices the cut is empty.
        s.view.showPoint(sim::phantomRobotToImage().apply(Vec3(0, 0.049, -0.01)));
        QVERIFY(!s.view.layerActor(SliceView::kCriticalLayer)->GetVisibility());
    }
    void panelLinksTheViews()
    {
        ImageViewsPanel panel;
        panel.resize(1000, 640);
        panel.setState(phantomState());
        panel.show();
        QVERIFY(QTest::qWaitForWindowExposed(&panel));
        QVERIFY(!panel.phantomButton()->isVisibleTo(&panel));
        panel.setPhantomAvailable(true);
        QVERIFY(panel.phantomButton()->isVisibleTo(&panel));
        int phantomRequests = 0;
        connect(&panel, &ImageViewsPanel::phantomRequested, this, [&] { ++phantomRequests; });
        QTest::mouseClick(panel.phantomButton(), Qt::LeftButton);
        QCOMPARE(phantomRequests, 1);
        // Every control and view has a name for the accessibility tree.
        for (QWidget* w : panel.findChildren<QWidget*>()) {
            if (qobject_cast<QPushButton*>(w) || qobject_cast<QComboBox*>(w) || qobject_cast<SliceView*>(w))
                QVERIFY2(!w->accessibleName().isEmpty(), qPrintable(w->objectName()));
        }
        // Window/level of one view applies to all; the preset box follows.
        panel.view(SliceOrientation::Coronal)->setWindowLevel(kWindowLevelPresets[2].windowLevel);
        for (SliceOrientation o : kSliceOrientations)
            QCOMPARE(panel.view(o)->windowLevel(), kWindowLevelPresets[2].windowLevel);
        QCOMPARE(panel.presetBox()->currentIndex(), 2);
        // A pick on the axial plane moves the sagittal and coronal planes through it.
        SliceView* axial = panel.view(SliceOrientation::Axial);
        const Vec3 lps = beadLps(4);
        axial->showPoint(lps);
        axial->grabImage();
        std::optional<ImagePick> picked;
        connect(&panel, &ImageViewsPanel::targetPicked, this, [&](const ImagePick& p) { picked = p; });
        QTest::mouseClick(axial, Qt::LeftButton, {}, axial->positionOf(lps).toPoint());
        QVERIFY(picked);
        QCOMPARE(panel.view(SliceOrientation::Sagittal)->slicePosition(), picked->lps.x());
        QCOMPARE(panel.view(SliceOrientation::Coronal)->slicePosition(), picked->lps.y());
        QVERIFY(panel.pickLabel()->text().startsWith(QStringLiteral("Target: LPS (")));
    }
    void consoleImagesFeedTheTarget()
    {
        const ConsoleGeometry geometry;
        MainWindow window(geometry, nullptr, false);
        window.resize(1280, 800);
        window.show();
        app::ImageGuidance guidance(window);
        QVERIFY(!guidance.dock()->isVisible());
        std::optional<Vec3> sent;
        connect(&window, &MainWindow::setTargetRequested, this,
                [&](double x, double y, double z) { sent = Vec3(x, y, z); });

        // A truncated file: the error names the file and the reason; nothing is shown.
        QTemporaryDir dir;
        const QString good = dir.filePath(QStringLiteral("ct.nrrd")), bad = dir.filePath(QStringLiteral("cut.nrrd"));
        QVERIFY(imaging::writeNrrd(phantomCt(), good.toStdString(), false).ok());
        QVERIFY(QFile::copy(good, bad));
        QVERIFY(QFile::resize(bad, QFileInfo(bad).size() / 2));
        QVERIFY(!guidance.loadFile(bad));
        QVERIFY2(guidance.lastError().contains(bad), qPrintable(guidance.lastError()));
        QVERIFY(guidance.panel()->volumeLabel()->text().startsWith(QStringLiteral("Not loaded: ")));
        QVERIFY(!guidance.state().volume);
        QVERIFY(!guidance.panel()->view(SliceOrientation::Axial)->showsImage());

        // A file: shown, not registered: no needle planes, and a pick cannot plan.
        QVERIFY(guidance.loadFile(good));
        QVERIFY(guidance.state().volume && !guidance.state().registered);
        QVERIFY(guidance.dock()->isVisible());
        QVERIFY(QTest::qWaitForWindowExposed(guidance.dock()));
        guidance.setSlaveState(SlaveViewState{});
        QVERIFY(!guidance.panel()->view(SliceOrientation::NeedleInPlane)->showsImage());
        SliceView* axial = guidance.panel()->view(SliceOrientation::Axial);
        const Vec3 lps = beadLps(2);
        axial->showPoint(lps);
        axial->grabImage();
        QTest::mouseClick(axial, Qt::LeftButton, {}, axial->positionOf(lps).toPoint());
        QVERIFY(axial->targetPick().has_value());
        QVERIFY(!sent);
        QVERIFY(guidance.panel()->volumeLabel()->text().startsWith(QStringLiteral("No registration")));

        // The phantom's CT, registered by its placement: the pick goes out as the target (robot, m).
        guidance.setPhantom(&geometry.phantom);
        QVERIFY(guidance.loadPhantom());
        QVERIFY(guidance.state().registered && guidance.state().hasCriticalStructure);
        SlaveViewState slave;
        slave.mu = Vec3(0.1, 0.05, 0);
        slave.needleDepth = 0.02;
        guidance.setSlaveState(slave);
        QVERIFY(guidance.panel()->view(SliceOrientation::NeedleInPlane)->showsImage());
        QVERIFY(guidance.state().needleKnown && guidance.state().needleDepth == 0.02);
        axial->showPoint(lps);
        axial->grabImage();
        // A bead, beside the phantom's block, is beyond the slave's workspace: refused, not sent.
        QTest::mouseClick(axial, Qt::LeftButton, {}, axial->positionOf(lps).toPoint());
        QVERIFY(!sent);
        QVERIFY(guidance.plan() && !guidance.planCheck().ok());
        QVERIFY2(guidance.panel()->pickLabel()->text().contains(QStringLiteral("plan refused: ")),
                 qPrintable(guidance.panel()->pickLabel()->text()));
        // The almond's centre: planned, checked, sent (robot, m).
        const Vec3 almond = geometry.phantom.target.centre;
        const Vec3 almondLps = sim::phantomRobotToImage().apply(almond);
        axial->showPoint(almondLps);
        axial->grabImage();
        QTest::mouseClick(axial, Qt::LeftButton, {}, axial->positionOf(almondLps).toPoint());
        QVERIFY2(sent, planning::describe(guidance.planCheck()).c_str());
        QVERIFY2((*sent - almond).norm() < 0.5e-3, qPrintable(QString::number((*sent - almond).norm() * 1e3) + " mm"));
        QVERIFY(guidance.panel()->pickLabel()->text().contains(QStringLiteral("sent as the target (reachable")));
        // A new plan's target: the patient's planes go through it.
        slave.targetSet = true;
        slave.target = geometry.phantom.features.beads[4].centre;
        guidance.setSlaveState(slave);
        const Vec3 target = sim::phantomRobotToImage().apply(slave.target);
        for (SliceOrientation o : {SliceOrientation::Axial, SliceOrientation::Sagittal, SliceOrientation::Coronal})
            QVERIFY(std::abs(guidance.panel()->view(o)->slicePosition() - target[scrollAxis(o)]) < 1e-12);
    }
    void registrationInTheImagesWindow()
    {
        // A loaded image (the phantom's CT as a file: not registered) registered in the window.
        const ConsoleGeometry geometry;
        MainWindow window(geometry, nullptr, false);
        window.resize(1280, 800);
        window.show();
        app::ImageGuidance guidance(window);
        std::optional<Vec3> sent;
        connect(&window, &MainWindow::setTargetRequested, this,
                [&](double x, double y, double z) { sent = Vec3(x, y, z); });
        guidance.setPhantom(&geometry.phantom);
        QTemporaryDir dir;
        const QString file = dir.filePath(QStringLiteral("ct.nrrd"));
        QVERIFY(imaging::writeNrrd(phantomCt(), file.toStdString(), false).ok());
        QVERIFY(guidance.loadFile(file));
        QVERIFY(!guidance.state().registered);
        app::FiducialRegistration& reg = *guidance.registration();
        const sim::PhantomFeatures& f = geometry.phantom.features;
        QCOMPARE(reg.count(), f.beadCount);
        QCOMPARE(reg.table()->rowCount(), f.beadCount);
        QCOMPARE(reg.table()->accessibleName(), QStringLiteral("Fiducials"));
        QVERIFY(reg.simulatedButton()->isVisibleTo(&window));

        // Nothing touched: refused, with why.
        QTest::mouseClick(reg.registerButton(), Qt::LeftButton);
        QVERIFY(!reg.registration());
        QVERIFY2(reg.resultLabel()->text().startsWith(QStringLiteral("Refused: 0 included")),
                 qPrintable(reg.resultLabel()->text()));

        // "Touch fiducial" takes the tip of the latest snapshot (disabled without one).
        QVERIFY(!reg.touchButton()->isEnabled());
        SlaveViewState slave;
        slave.mu = Vec3(0.05, -0.03, 0);
        slave.needleDepth = 0.03;
        slave.targetSet = false;
        guidance.setSlaveState(slave);
        QVERIFY(reg.touchButton()->isEnabled());
        reg.table()->selectRow(1);
        QTest::mouseClick(reg.touchButton(), Qt::LeftButton);
        QVERIFY(reg.robotPosition(1));
        QCOMPARE(*reg.robotPosition(1), guidance.state().needleTip());
        QVERIFY(reg.table()->item(1, app::FiducialRegistration::kRobotColumn)->text() != QStringLiteral("not touched"));

        // The simulated rig's beads, paired with the image's: registered, the views follow.
        QTest::mouseClick(reg.simulatedButton(), Qt::LeftButton);
        for (int r = 0; r < reg.count(); ++r)
            QVERIFY(reg.robotPosition(r));
        QTest::mouseClick(reg.registerButton(), Qt::LeftButton);
        QVERIFY2(reg.registration(), qPrintable(reg.resultLabel()->text()));
        QVERIFY2(reg.registration()->fre < 0.3e-3, qPrintable(reg.resultLabel()->text()));
        QVERIFY(reg.resultLabel()->text().startsWith(QStringLiteral("Registered: FRE ")));
        QVERIFY(guidance.state().registered);
        QVERIFY(guidance.panel()->volumeLabel()->text().contains(
            QStringLiteral("registered to the robot (by 6 fiducials, FRE ")));
        for (int n = 0; n < f.beadCount; ++n) {
            const Vec3 lps = beadLps(n);
            const Vec3 robot = f.beads[static_cast<std::size_t>(n)].centre;
            QVERIFY((guidance.state().imageToRobot.apply(lps) - robot).norm() < 0.3e-3);
            QVERIFY(!reg.table()->item(n, app::FiducialRegistration::kErrorColumn)->text().isEmpty());
        }
        // A pick on the registered image: the target in robot coordinates, its predicted TRE.
        SliceView* axial = guidance.panel()->view(SliceOrientation::Axial);
        QVERIFY(QTest::qWaitForWindowExposed(guidance.dock()));
        const Vec3 almond = geometry.phantom.target.centre;
        const Vec3 almondLps = guidance.state().imageToRobot.inverse().apply(almond);
        axial->showPoint(almondLps);
        axial->grabImage();
        QTest::mouseClick(axial, Qt::LeftButton, {}, axial->positionOf(almondLps).toPoint());
        QVERIFY2(sent, planning::describe(guidance.planCheck()).c_str());
        QVERIFY2((*sent - almond).norm() < 0.5e-3, qPrintable(QString::number((*sent - almond).norm() * 1e3)));
        QVERIFY(reg.predictedTre() && *reg.predictedTre() > 0 && *reg.predictedTre() < 0.5e-3);
        QVERIFY2(reg.resultLabel()->text().contains(QStringLiteral("predicted TRE at the target")),
                 qPrintable(reg.resultLabel()->text()));

        // One fiducial mistouched by 8 mm: refused on the FRE; the bad one has the largest error.
        reg.setRobotPosition(0, *reg.robotPosition(0) + Vec3(0.008, 0, 0));
        QVERIFY(!reg.registerFiducials());
        QVERIFY2(reg.resultLabel()->text().startsWith(QStringLiteral("Refused: FRE ")),
                 qPrintable(reg.resultLabel()->text()));
        QVERIFY(reg.resultLabel()->text().contains(QStringLiteral("above the limit of 2.0 mm")));
        const auto error = [&](int r) {
            return reg.table()->item(r, app::FiducialRegistration::kErrorColumn)->text().split(' ')[0].toDouble();
        };
        for (int r = 1; r < reg.count(); ++r)
            QVERIFY(error(0) > error(r));
        // Excluded (its check box): registered without it; its error shown, marked not used.
        reg.table()->item(0, app::FiducialRegistration::kUseColumn)->setCheckState(Qt::Unchecked);
        QVERIFY(reg.registerFiducials());
        QVERIFY(reg.resultLabel()->text().contains(QStringLiteral("over 5 fiducials")));
        QVERIFY(reg.table()
                    ->item(0, app::FiducialRegistration::kErrorColumn)
                    ->text()
                    .endsWith(QStringLiteral("(not used)")));
        QVERIFY(error(0) > 7.5 && error(0) < 8.5);
        // Too few included.
        for (int r = 1; r < 4; ++r)
            reg.setIncluded(r, false);
        QVERIFY(!reg.registerFiducials());
        QVERIFY(reg.resultLabel()->text().startsWith(QStringLiteral("Refused: 2 included")));
        // Collinear fiducials: refused with the maths' reason.
        reg.setImageFiducials({Vec3(0, 0, 0), Vec3(0.01, 0, 0), Vec3(0.02, 0, 0), Vec3(0.03, 0, 0)});
        QVERIFY(!reg.registration());
        for (int r = 0; r < 4; ++r)
            reg.setRobotPosition(r, Vec3(0, 0.01 * r, 0));
        QVERIFY(!reg.registerFiducials());
        QVERIFY2(reg.resultLabel()->text().contains(QStringLiteral("collinear")),
                 qPrintable(reg.resultLabel()->text()));
    }
    void registrationSendsTheStructureToTheLoop()
    {
        // The console's stack on the simulated rig and its Images window (connected as the console
        // connects them): registering sends the image's vessel to the loop, which measures the shaft.
        const Json config = parseJsonText(test::readFile(defaultRigConfigPath()), "default").value();
        QTemporaryDir dir;
        app::ConsoleStackOptions o;
        o.realTimeScheduling = false;
        o.record = true;
        o.session.path = dir.filePath(QStringLiteral("images.nss")).toStdString();
        const ConsoleGeometry geometry;
        MainWindow window(geometry, nullptr, false);
        app::ImageGuidance guidance(window);
        app::ConsoleStack stack(o); // stopped (by its destructor too) before the window goes
        NS_VERIFY_OK(stack.start(config));
        app::ConsoleController& c = *stack.controller();
        const sim::PhantomParams phantom = sim::PhantomParams::fromJson(JsonReader(config, "").object("phantom"));
        guidance.setPhantom(&phantom);
        std::optional<Vec3> sent;
        connect(&window, &MainWindow::setTargetRequested, this, [&](double x, double y, double z) {
            sent = Vec3(x, y, z);
            c.setTarget(x, y, z); // as the console's window connects it
        });
        app::connectImagesToLoop(guidance, c, stack.planReview(), stack.recording());
        const auto pollUntil = [&c](const std::function<bool(const ControlSnapshot&)>& done) {
            QElapsedTimer t;
            t.start();
            while (t.elapsed() < 10000) {
                c.poll();
                if (done(c.snapshot())) return true;
                std::this_thread::sleep_for(std::chrono::milliseconds(app::ConsoleController::kDisplayIntervalMs));
            }
            return false;
        };
        const auto finite = [](const ControlSnapshot& s) { return std::isfinite(s.breachDistance); };
        QVERIFY(pollUntil([](const ControlSnapshot& s) { return s.state == SafetyState::Ready; }));
        QVERIFY(!finite(c.snapshot()));

        // A loaded file is not registered: no structure for the loop.
        const QString file = dir.filePath(QStringLiteral("ct.nrrd"));
        QVERIFY(imaging::writeNrrd(sim::makePhantomCt(phantom), file.toStdString(), false).ok());
        QVERIFY(guidance.loadFile(file));
        QVERIFY(!guidance.structure());
        QCOMPARE(guidance.structureCommand().action, OperatorAction::ClearStructure);
        for (int n = 0; n < 5; ++n) {
            std::this_thread::sleep_for(std::chrono::milliseconds(app::ConsoleController::kDisplayIntervalMs));
            c.poll();
            QVERIFY(!finite(c.snapshot()));
        }

        // Registered on the rig's beads: the vessel found in the image, in the robot frame, goes
        // to the loop, whose snapshot measures the shaft (RCM -> tip) against it.
        app::FiducialRegistration& reg = *guidance.registration();
        QVERIFY(reg.useSimulatedBeads());
        QVERIFY2(reg.registerFiducials(), qPrintable(reg.resultLabel()->text()));
        QVERIFY(guidance.structure());
        const planning::Capsule& vessel = *guidance.structure();
        const sim::PhantomVessel& truth = phantom.features.vessel;
        // The axis' ends as found (either way round) within 1 mm of the configured vessel's.
        const double ends = std::min(std::max((vessel.from - truth.from).norm(), (vessel.to - truth.to).norm()),
                                     std::max((vessel.from - truth.to).norm(), (vessel.to - truth.from).norm()));
        QVERIFY2(ends < 1e-3, qPrintable(QString::number(ends * 1e3) + " mm"));
        QVERIFY(std::abs(vessel.radius - truth.radius) < 0.2e-3);
        QVERIFY(pollUntil(finite));
        const ControlSnapshot& s = c.snapshot();
        const Vec3 tip(s.sample.tipPosition[0], s.sample.tipPosition[1], s.sample.tipPosition[2]);
        const double expected = planning::segmentDistance(Vec3::Zero(), tip, vessel.from, vessel.to) - vessel.radius;
        QVERIFY2(
            std::abs(s.breachDistance - expected) < 1e-4,
            qPrintable(QString::number(s.breachDistance * 1e3) + " mm, expected " + QString::number(expected * 1e3)));
        QVERIFY(s.breachDistance > 0);
        QVERIFY2(QString::fromStdString(c.viewState().procedure.clearance)
                     .startsWith(QStringLiteral("Distance to vessel: ")),
                 c.viewState().procedure.clearance.c_str());

        // Picks on the registered image are planned and checked: beyond the tilt cone refused
        // (nothing sent), the almond's centre accepted and sent; both go into the session.
        const imaging::RigidTransform toImage = guidance.state().imageToRobot.inverse();
        const Vec3 wide = toImage.apply(Vec3(0.04, 0, -0.02));
        emit guidance.panel()->targetPicked(ui::ImagePick{wide, Vec3::Zero()});
        QVERIFY(guidance.plan() && !guidance.planCheck().ok());
        QCOMPARE(guidance.planCheck().limit, planning::PlanLimit::Tilt);
        QVERIFY(!sent);
        QVERIFY2(guidance.panel()->pickLabel()->text().contains(QStringLiteral("plan refused: ")),
                 qPrintable(guidance.panel()->pickLabel()->text()));
        const Vec3 almond = phantom.target.centre;
        emit guidance.panel()->targetPicked(ui::ImagePick{toImage.apply(almond), Vec3::Zero()});
        QVERIFY2(guidance.planCheck().ok(), planning::describe(guidance.planCheck()).c_str());
        QVERIFY(sent && (*sent - almond).norm() < 1e-9);
        const planning::Plan plan = *guidance.plan();
        const planning::PlanCheck check = guidance.planCheck();
        QVERIFY(check.clearance.checked && check.clearance.distance > 0);
        const imaging::Registration used = *reg.registration();
        const double tre = *reg.predictedTre();
        std::vector<double> errors; // m, each fiducial's (a new image clears them)
        for (int n = 0; n < reg.count(); ++n)
            errors.push_back(*reg.fiducial(n).error);
        QVERIFY(pollUntil([](const ControlSnapshot& x) { return x.targetSet; }));

        // A new, unregistered image clears it.
        QVERIFY(guidance.loadFile(file));
        QVERIFY(pollUntil([](const ControlSnapshot& x) { return !std::isfinite(x.breachDistance); }));
        stack.stop();

        // `session info --json`: the plan and the registration it used, as planned.
        const auto info = test::runCli({"session", "info", o.session.path});
        QVERIFY2(info.exitCode == 0, info.err.c_str());
        const Json j = Json::parse(info.out);
        const Json& ip = j["image_plan"];
        QCOMPARE(j["image_plans"].get<int>(), 2);
        const auto near = [](const Json& mm, const Vec3& m) {
            return mm.is_array() && mm.size() == 3 &&
                   (Vec3(mm[0].get<double>(), mm[1].get<double>(), mm[2].get<double>()) * 1e-3 - m).norm() < 1e-9;
        };
        QVERIFY2(near(ip["target_robot_mm"], plan.targetRobot), ip.dump().c_str());
        QVERIFY(near(ip["target_lps_mm"], plan.targetLps));
        QVERIFY(near(ip["entry_robot_mm"], Vec3::Zero()));
        QVERIFY(near(ip["entry_lps_mm"], plan.entryLps));
        QVERIFY(ip["reachable"].get<bool>());
        QCOMPARE(ip["check"].get<std::string>(), planning::describe(check));
        QVERIFY(std::abs(ip["min_clearance_mm"].get<double>() - check.clearance.distance * 1e3) < 1e-9);
        QVERIFY(std::abs(ip["margin_mm"].get<double>() - phantomMargin(config) * 1e3) < 1e-9);
        QVERIFY(std::abs(ip["tre_estimate_mm"].get<double>() - tre * 1e3) < 1e-9);
        const Json& rj = j["registration"];
        QCOMPARE(rj["source"].get<std::string>(), std::string("fiducials"));
        QVERIFY(std::abs(rj["fre_mm"].get<double>() - used.fre * 1e3) < 1e-9);
        QVERIFY(near(rj["translation_mm"], used.imageToRobot.translation));
        for (int r = 0; r < 3; ++r)
            for (int k = 0; k < 3; ++k)
                QVERIFY(std::abs(rj["rotation"][r][k].get<double>() - used.imageToRobot.rotation(r, k)) < 1e-9);
        QCOMPARE(rj["fiducials"].size(), errors.size());
        for (std::size_t n = 0; n < errors.size(); ++n) {
            const Json& f = rj["fiducials"][n];
            QVERIFY(f["used"].get<bool>());
            QVERIFY(std::abs(f["error_mm"].get<double>() - errors[n] * 1e3) < 1e-9);
            QVERIFY(std::abs(errors[n] - used.pointErrors[n]) < 1e-12);
        }
        QVERIFY(rj["excluded"].empty());
        QVERIFY(j["registration"]["time_s"].get<double>() <= ip["time_s"].get<double>());
    }
    void volumeOutlineInTheRobotFrame()
    {
        // The phantom's CT box, mapped back through the registration: the block (100 x 100 mm,
        // centred on the entry point, from the surface down) with 8 mm of air and half a voxel more.
        const sim::PhantomParams phantom = sim::PhantomParams::defaults();
        VolumeOutline outline;
        outline.setVolume(&phantomCt(), sim::phantomRobotToImage().inverse(), true);
        QVERIFY(outline.boxActor()->GetVisibility());
        const Vec3 lo = outline.cornersMm()[0], hi = outline.cornersMm()[7];
        const Vec3 half = 0.5 * phantomCt().spacing * 1e3;
        QVERIFY2(std::abs(lo.x() - (-50 - 8 - half.x())) < 0.3, qPrintable(QString::number(lo.x())));
        QVERIFY(std::abs(lo.y() - (-50 - 8 - half.y())) < 0.3);
        QVERIFY(std::abs(hi.z() - (8 + half.z())) < 1.0);
        QVERIFY(std::abs(lo.z() - (-phantom.totalThickness() * 1e3 - 8 - half.z())) < 1.0);
        // The slices' outlines are shown with a registration, and nothing without one.
        std::array<SlicePlane, 3> planes;
        std::array<SliceField, 3> fields;
        for (std::size_t i = 0; i < 3; ++i) {
            planes[i] = orthogonalPlane(kSliceOrientations[i], volumeCentre(phantomCt()));
            fields[i] = orthogonalField(phantomCt(), planes[i]);
        }
        outline.setSlices(planes, fields);
        QVERIFY(outline.slicesActor()->GetVisibility());
        outline.setVolume(&phantomCt(), {}, false);
        QVERIFY(!outline.boxActor()->GetVisibility() && !outline.slicesActor()->GetVisibility());
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat(); // before QApplication (design/QT_VTK.md)
    QApplication app(argc, argv);
    TestUiSliceView test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_slice_view.moc"
