// The 3D views under Xvfb (label gl): VTK renders inside the Qt 6 QOpenGLWidget, the pictures
// show the scene, the needle and the master move with the state, the almond target is visible.
#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/slave_kinematics.hpp"
#include "ui/master_scene.hpp"
#include "ui/slave_scene.hpp"
#include "ui/surface_format.hpp"
#include "ui/vtk_view.hpp"

#include <QApplication>
#include <QHBoxLayout>
#include <QtTest>
#include <set>
#include <vtkCommand.h>
#include <vtkCoordinate.h>
#include <vtkRenderer.h>
#include <vtkTextActor.h>

using namespace ns;
using namespace ns::ui;

namespace {

int countPixels(const QImage& img, const std::function<bool(QColor)>& match, QRect area = {})
{
    if (area.isNull()) area = img.rect();
    int n = 0;
    for (int y = std::max(0, area.top()); y <= std::min(img.height() - 1, area.bottom()); ++y) {
        for (int x = std::max(0, area.left()); x <= std::min(img.width() - 1, area.right()); ++x) {
            if (match(img.pixelColor(x, y))) ++n;
        }
    }
    return n;
}

int distinctColours(const QImage& img)
{
    std::set<QRgb> colours;
    for (int y = 0; y < img.height(); y += 2) {
        for (int x = 0; x < img.width(); x += 2)
            colours.insert(img.pixel(x, y));
    }
    return static_cast<int>(colours.size());
}

int differingPixels(const QImage& a, const QImage& b)
{
    if (a.size() != b.size()) return a.width() * a.height();
    int n = 0;
    for (int y = 0; y < a.height(); ++y) {
        for (int x = 0; x < a.width(); ++x) {
            const QColor p = a.pixelColor(x, y), q = b.pixelColor(x, y);
            if (std::abs(p.red() - q.red()) + std::abs(p.green() - q.green()) + std::abs(p.blue() - q.blue()) > 30) ++n;
        }
    }
    return n;
}

/// Brown like the almond: red dominant, blue well below (the skin is pinker, the gel bluer).
bool almondLike(QColor c)
{
    return c.red() > 50 && c.green() < 0.78 * c.red() && c.blue() < 0.5 * c.red() && c.green() > c.blue();
}

/// The scene point's pixel in a grab of the view (device pixels, y down).
QPoint project(vtkRenderer* renderer, const Vec3& mm, const QImage& grab)
{
    renderer->SetWorldPoint(mm.x(), mm.y(), mm.z(), 1.0);
    renderer->WorldToDisplay();
    double d[3];
    renderer->GetDisplayPoint(d);
    return {static_cast<int>(std::lround(d[0])), grab.height() - 1 - static_cast<int>(std::lround(d[1]))};
}

/// A text actor's rectangle in a grab of the view (device pixels, y down); empty if hidden.
QRect textRect(vtkTextActor* text, vtkRenderer* renderer, const QImage& grab)
{
    if (!text->GetVisibility() || !text->GetInput() || !*text->GetInput()) return {};
    double bb[4];
    text->GetBoundingBox(renderer, bb); // x0, x1, y0, y1 relative to the actor's position, y up
    const int* at = text->GetActualPositionCoordinate()->GetComputedDisplayValue(renderer);
    const int x0 = at[0] + static_cast<int>(std::floor(bb[0]));
    const int x1 = at[0] + static_cast<int>(std::ceil(bb[1]));
    const int y0 = at[1] + static_cast<int>(std::floor(bb[2]));
    const int y1 = at[1] + static_cast<int>(std::ceil(bb[3]));
    return QRect(QPoint(x0, grab.height() - 1 - y1), QPoint(x1, grab.height() - 1 - y0));
}

QString rectText(const QRect& r)
{
    return QStringLiteral("(%1,%2 %3x%4)").arg(r.x()).arg(r.y()).arg(r.width()).arg(r.height());
}

struct SlaveFixture {
    SlaveGeometry geometry = SlaveGeometry::defaults();
    SlaveScene scene;
    VtkView view;
    explicit SlaveFixture(const PhantomGeometry& phantom = PhantomGeometry::defaults()) : scene(geometry, phantom)
    {
        view.addRenderer(scene.renderer());
        view.addRenderer(scene.closeUpRenderer());
        view.resize(640, 480);
        view.show();
    }
};

} // namespace

class TestUiGlViews : public QObject {
    Q_OBJECT
private slots:
    void slaveViewShowsTheScene()
    {
        SlaveFixture f;
        QVERIFY(QTest::qWaitForWindowExposed(&f.view));
        QTRY_VERIFY_WITH_TIMEOUT(f.view.frameCount() > 0, 10000);
        QVERIFY(f.view.isReady());
        const QImage img = f.view.grabImage();
        QVERIFY(!img.isNull());
        QVERIFY2(distinctColours(img) > 200, qPrintable(QString::number(distinctColours(img))));
        // Not just the background gradient: the scene covers a good part of the picture.
        const QColor corner = img.pixelColor(2, img.height() / 2);
        const int different = countPixels(img, [&](QColor c) {
            return std::abs(c.red() - corner.red()) + std::abs(c.green() - corner.green()) +
                       std::abs(c.blue() - corner.blue()) >
                   60;
        });
        QVERIFY2(different > img.width() * img.height() / 10, qPrintable(QString::number(different)));
    }

    void needleMovesBetweenTwoPoses()
    {
        SlaveFixture f;
        QVERIFY(QTest::qWaitForWindowExposed(&f.view));
        SlaveViewState a;
        f.scene.update(a);
        const QImage first = f.view.grabImage();

        SlaveViewState b;
        b.mu = Vec3(deg2rad(12.0), deg2rad(-8.0), deg2rad(10.0));
        b.needleDepth = 0.035;
        f.scene.update(b);
        const QImage second = f.view.grabImage();
        const int changed = differingPixels(first, second);
        QVERIFY2(changed > 2000, qPrintable(QString::number(changed)));

        // The tip (yellow marker) is drawn where the kinematics put it.
        const Vec3 tip = needleTip(SlavePose{b.mu, b.plateDistance}, b.needleDepth) * 1e3;
        const QPoint p = project(f.scene.renderer(), tip, second);
        const auto yellow = [](QColor c) { return c.red() > 170 && c.green() > 140 && c.blue() < 120; };
        QVERIFY2(countPixels(second, yellow, QRect(p - QPoint(4, 4), QSize(9, 9))) > 0,
                 qPrintable(QStringLiteral("no tip colour near (%1, %2)").arg(p.x()).arg(p.y())));
        QCOMPARE(countPixels(first, yellow, QRect(p - QPoint(2, 2), QSize(5, 5))), 0);
    }

    void targetIsVisible()
    {
        int withTarget = 0, withoutTarget = 0;
        {
            SlaveFixture f;
            QVERIFY(QTest::qWaitForWindowExposed(&f.view));
            const QImage img = f.view.grabImage();
            // The legend's swatch has the target's colour: counted apart.
            QRect legend;
            for (vtkTextActor* a : f.scene.legendActors())
                legend |= textRect(a, f.scene.renderer(), img);
            withTarget = countPixels(img, almondLike) - countPixels(img, almondLike, legend);
            // and where the target is
            const QPoint c = project(f.scene.renderer(), PhantomGeometry::defaults().targetCentre * 1e3, img);
            QVERIFY(countPixels(img, almondLike, QRect(c - QPoint(6, 6), QSize(13, 13))) > 40);
        }
        {
            PhantomGeometry bare = PhantomGeometry::defaults();
            bare.hasTarget = false;
            SlaveFixture f(bare);
            QVERIFY(QTest::qWaitForWindowExposed(&f.view));
            const QImage img = f.view.grabImage();
            QRect legend;
            for (vtkTextActor* a : f.scene.legendActors())
                legend |= textRect(a, f.scene.renderer(), img);
            withoutTarget = countPixels(img, almondLike) - countPixels(img, almondLike, legend);
        }
        QVERIFY2(withTarget > 150 && withoutTarget < 10,
                 qPrintable(QStringLiteral("%1 vs %2").arg(withTarget).arg(withoutTarget)));
    }

    void trajectoryAndDistance()
    {
        SlaveFixture f;
        SlaveViewState s;
        for (int i = 0; i <= 40; ++i) {
            s.needleDepth = i * 0.0005; // 0.5 mm steps
            f.scene.update(s);
        }
        QCOMPARE(f.scene.trajectorySize(), 40); // depth 0 is not part of the trajectory
        s.needleDepth = 0.020;
        f.scene.update(s); // no movement, no new point
        QCOMPARE(f.scene.trajectorySize(), 40);
        const std::string text = f.scene.overlayText();
        QVERIFY2(text.find("Tip to target 20.0 mm") != std::string::npos, text.c_str());
        QVERIFY2(text.find("off-axis 0.0 mm") != std::string::npos, text.c_str());
        QVERIFY2(text.find("Depth 20.0 mm") != std::string::npos, text.c_str());
        // a long session keeps only the newest points
        for (int i = 0; i < SlaveScene::kTrailCapacity + 100; ++i) {
            s.mu = Vec3(deg2rad(10.0) * std::sin(i * 0.1), deg2rad(10.0) * std::cos(i * 0.1), 0); // ~0.35 mm steps
            f.scene.update(s);
        }
        QCOMPARE(f.scene.trajectorySize(), SlaveScene::kTrailCapacity);
        s.trajectoryEpoch = 1;
        f.scene.update(s);
        QCOMPARE(f.scene.trajectorySize(), 1);
        s.targetSet = false;
        f.scene.update(s);
        QVERIFY(f.scene.overlayText().find("No target set") != std::string::npos);
    }

    void overlayTextIsRateLimitedButNeverLeftStale()
    {
        // VTK re-rasterises a changed text: the scene shows a new text at most every
        // TextRefresh::kInterval, keeps it pending meanwhile, and a later update shows the newest.
        SlaveFixture f;
        SlaveViewState s;
        s.needleDepth = 0.010;
        f.scene.update(s);
        QTest::qWait(static_cast<int>(scene::TextRefresh::kInterval.count()) + 30);
        s.needleDepth = 0.011;
        f.scene.update(s);
        const std::string first = f.scene.overlayText();
        QVERIFY2(first.find("Depth 11.0 mm") != std::string::npos, first.c_str());
        QCOMPARE(f.scene.shownOverlayText(), first); // the interval had passed: shown at once
        QVERIFY(!f.scene.textPending());
        s.needleDepth = 0.012;
        f.scene.update(s); // right after the last refresh (unless this machine stalled that long)
        const std::string second = f.scene.overlayText();
        QVERIFY2(second.find("Depth 12.0 mm") != std::string::npos, second.c_str());
        if (f.scene.textPending()) {
            QCOMPARE(f.scene.shownOverlayText(), first);
        } else {
            QCOMPARE(f.scene.shownOverlayText(), second);
        }
        QTest::qWait(static_cast<int>(scene::TextRefresh::kInterval.count()) + 30);
        f.scene.update(s); // same state again (what MainWindow does while textPending())
        QVERIFY(!f.scene.textPending());
        QCOMPARE(f.scene.shownOverlayText(), second);
    }

    void trajectoryIsDrawnBesideTheNeedle()
    {
        // The tip went in along a tilted line (fed sample by sample), then the needle was steered
        // upright: the old path shows as the trajectory next to the needle, in the close-up too.
        SlaveFixture f;
        QVERIFY(QTest::qWaitForWindowExposed(&f.view));
        const Vec3 tiltedMu(deg2rad(-14.0), 0.0, 0.0);
        for (int i = 1; i <= 300; ++i) {
            f.scene.appendTrajectory(needleTip(SlavePose{tiltedMu, 0.080}, i * 0.0001));
        }
        SlaveViewState s;
        s.needleDepth = 0.030;
        f.scene.update(s);
        QVERIFY(f.scene.trajectorySize() > 100);
        const QImage img = f.view.grabImage();
        const Vec3 mid = needleTip(SlavePose{tiltedMu, 0.080}, 0.022) * 1e3;
        const auto orange = [](QColor c) {
            return c.red() > 170 && c.green() > 80 && c.green() < 190 && c.blue() < 110;
        };
        const QPoint p = project(f.scene.closeUpRenderer(), mid, img);
        QVERIFY2(countPixels(img, orange, QRect(p - QPoint(3, 3), QSize(7, 7))) > 0,
                 qPrintable(QStringLiteral("no trajectory near (%1, %2) in the close-up").arg(p.x()).arg(p.y())));
        s.trajectoryEpoch = 5; // a new session: the old path goes
        f.scene.update(s);
        QCOMPARE(countPixels(f.view.grabImage(), orange, QRect(p - QPoint(3, 3), QSize(7, 7))), 0);
    }

    void needleLineIsExtendedToTheTargetDepth()
    {
        SlaveFixture f;
        QVERIFY(QTest::qWaitForWindowExposed(&f.view));
        SlaveViewState s;
        s.mu = Vec3(deg2rad(4.0), deg2rad(-6.0), 0.0);
        s.needleDepth = 0.012;
        s.target = Vec3(0.010, -0.008, -0.060);
        f.scene.update(s);
        QVERIFY(f.scene.extensionVisible());
        const Vec3 down = -(eulerXyz(s.mu) * Vec3::UnitZ());
        const Vec3 tip = needleTip(SlavePose{s.mu, 0.080}, s.needleDepth) * 1e3;
        QVERIFY((f.scene.extensionStart() - tip).norm() < 1e-9);
        // It ends at the target's depth along the CURRENT axis (not at the target: off-axis).
        QVERIFY(std::abs(f.scene.extensionEnd().dot(down) - s.target.dot(down) * 1e3) < 1e-9);
        QVERIFY((f.scene.extensionEnd().cross(down)).norm() < 1e-9);
        QVERIFY((f.scene.extensionEnd() - s.target * 1e3).norm() > 5.0);
        // Drawn: the dashes' colour (through the gel's tint) at the middle of dashes, on screen.
        const QImage img = f.view.grabImage();
        const auto cyan = [](QColor c) { return c.blue() > 140 && c.green() > 120 && c.red() < 0.75 * c.green(); };
        int dashesSeen = 0;
        for (double mm = 1.5; mm < (f.scene.extensionEnd() - tip).norm() - 2; mm += 5.0) {
            const QPoint p = project(f.scene.renderer(), tip + mm * down, img);
            const bool inInset = p.x() > img.width() * SlaveScene::kCloseUpViewport[0] &&
                                 p.y() > img.height() * (1 - SlaveScene::kCloseUpViewport[3]);
            if (!inInset && countPixels(img, cyan, QRect(p - QPoint(2, 2), QSize(5, 5))) > 0) ++dashesSeen;
        }
        QVERIFY2(dashesSeen >= 5, qPrintable(QString::number(dashesSeen)));
        // Gone without a target, and once the tip is past the target's depth.
        s.targetSet = false;
        f.scene.update(s);
        QVERIFY(!f.scene.extensionVisible());
        s.targetSet = true;
        s.needleDepth = 0.065;
        f.scene.update(s);
        QVERIFY(!f.scene.extensionVisible());
    }

    void legendExplainsTheColours()
    {
        const auto legend = SlaveScene::legend();
        QCOMPARE(legend.size(), std::size_t(6));
        QStringList texts;
        for (const auto& e : legend)
            texts << QString::fromStdString(e.text);
        const QString all = texts.join('|');
        for (const char* word : {"target structure", "planned path", "needle tip", "tip trajectory",
                                 "line to the target depth", "stroke limit"})
            QVERIFY2(all.contains(QLatin1String(word)), qPrintable(all));
        QCOMPARE(legend[0].colour, SlaveScene::targetColour());
        QCOMPARE(legend[2].colour, SlaveScene::extensionColour());
        for (const QSize& size : {QSize(640, 480), QSize(340, 300)}) {
            SlaveFixture f;
            f.view.resize(size);
            QVERIFY(QTest::qWaitForWindowExposed(&f.view));
            f.scene.update(SlaveViewState{});
            const QImage img = f.view.grabImage();
            const auto actors = f.scene.legendActors();
            QCOMPARE(actors.size(), 2 * legend.size());
            for (std::size_t i = 0; i < legend.size(); ++i) {
                const QRect swatch = textRect(actors[2 * i], f.scene.renderer(), img);
                const QRect label = textRect(actors[2 * i + 1], f.scene.renderer(), img);
                QVERIFY2(img.rect().contains(swatch) && img.rect().contains(label), qPrintable(rectText(label)));
                QVERIFY(!swatch.intersects(label));
                // The swatch is painted in its colour.
                const Vec3 c = legend[i].colour * 255;
                const int n = countPixels(
                    img,
                    [&](QColor p) {
                        return std::abs(p.red() - c.x()) + std::abs(p.green() - c.y()) + std::abs(p.blue() - c.z()) <
                               45;
                    },
                    swatch);
                QVERIFY2(n > 8, qPrintable(QStringLiteral("%1: %2 pixels").arg(texts[int(i)]).arg(n)));
                for (std::size_t j = 0; j < i; ++j) // rows apart
                    QVERIFY(!label.intersects(textRect(actors[2 * j + 1], f.scene.renderer(), img)));
            }
        }
    }

    void labelsDoNotOverlap()
    {
        // The four leg labels and the overlay text, at the window's sizes (1280x800 and 1024x640
        // give the central view about 590x510 and 340x330) and several poses.
        for (const QSize& size : {QSize(640, 480), QSize(590, 510), QSize(340, 330), QSize(300, 260)}) {
            SlaveFixture f;
            f.view.resize(size);
            QVERIFY(QTest::qWaitForWindowExposed(&f.view));
            for (const Vec3& mu :
                 {Vec3(0, 0, 0), Vec3(deg2rad(6.3), deg2rad(-4), 0), Vec3(deg2rad(-15), deg2rad(10), deg2rad(20)),
                  Vec3(deg2rad(20), 0, 0), Vec3(0, deg2rad(-20), deg2rad(-25))}) {
                SlaveViewState s;
                s.mu = mu;
                s.target = Vec3(0.006, -0.004, -0.040);
                for (int i = 0; i < 4; ++i)
                    s.legLength[i] = 0.0805 + 0.001 * i;
                f.scene.update(s);
                QTest::qWait(static_cast<int>(scene::TextRefresh::kInterval.count()) + 10);
                f.scene.update(s); // texts shown
                const QImage img = f.view.grabImage();
                std::vector<QRect> rects;
                for (vtkTextActor* a : f.scene.legLabelActors())
                    rects.push_back(textRect(a, f.scene.renderer(), img));
                const QRect info = textRect(f.scene.infoActor(), f.scene.renderer(), img);
                QVERIFY2(img.rect().contains(info), qPrintable(rectText(info) + " in " + rectText(img.rect())));
                rects.push_back(info);
                for (std::size_t i = 0; i < rects.size(); ++i) {
                    QVERIFY(!rects[i].isEmpty());
                    for (std::size_t j = i + 1; j < rects.size(); ++j)
                        QVERIFY2(!rects[i].intersects(rects[j]),
                                 qPrintable(QStringLiteral("size %1x%2: label %3 %4 overlaps %5 %6")
                                                .arg(size.width())
                                                .arg(size.height())
                                                .arg(i + 1)
                                                .arg(rectText(rects[i]))
                                                .arg(j + 1)
                                                .arg(rectText(rects[j]))));
                }
            }
        }
    }

    // Draw on change: the close-up inset is drawn when the scene moved, and a frame for the main
    // view alone (a text) keeps its pixels, the very pixels a full render would draw.
    void closeUpIsDrawnOnlyWhenTheSceneMoved()
    {
        SlaveFixture f;
        f.view.setInset(f.scene.closeUpRenderer());
        QVERIFY(QTest::qWaitForWindowExposed(&f.view));
        SlaveViewState a;
        a.needleDepth = 0.020;
        f.scene.update(a);
        f.view.requestInsetRender();
        const QImage first = f.view.grabImage();
        const std::uint64_t insets = f.view.insetFrameCount();
        const std::uint64_t frames = f.view.frameCount();
        QVERIFY(insets >= 1);
        const auto& v = SlaveScene::kCloseUpViewport;
        const QRect inset(
            QPoint(int(std::ceil(v[0] * first.width())) + 1, int(std::ceil((1 - v[3]) * first.height())) + 1),
            QPoint(int(v[2] * first.width()) - 2, int((1 - v[1]) * first.height()) - 2));
        // A text-only change: the main view renders, the inset is kept.
        f.view.requestRender();
        const QImage textOnly = f.view.grabImage();
        QCOMPARE(f.view.frameCount(), frames + 1);
        QCOMPARE(f.view.insetFrameCount(), insets);
        QCOMPARE(differingPixels(first.copy(inset), textOnly.copy(inset)), 0);
        // The scene moved: the inset is drawn, and it shows the move.
        SlaveViewState b = a;
        b.needleDepth = 0.045;
        b.mu = Vec3(deg2rad(6.0), deg2rad(-4.0), 0.0);
        f.scene.update(b);
        f.view.requestInsetRender();
        const QImage moved = f.view.grabImage();
        QCOMPARE(f.view.insetFrameCount(), insets + 1);
        const int changed = differingPixels(textOnly.copy(inset), moved.copy(inset));
        QVERIFY2(changed > 50, qPrintable(QString::number(changed)));
        // A kept inset equals a drawn one, to its edges: the frame after a text-only render and a
        // full render of the same state are the same picture.
        f.view.requestRender();
        const QImage kept = f.view.grabImage();
        f.view.requestInsetRender();
        const QImage drawn = f.view.grabImage();
        QCOMPARE(f.view.insetFrameCount(), insets + 2);
        QCOMPARE(differingPixels(kept, drawn), 0);
    }

    // A window pass with several changed views renders all of them before it reads any back (the
    // driver rasterises one while the GUI thread draws the next), and each view still shows its
    // own picture, rendered once.
    void changedViewsAreAllRenderedBeforeAnyIsReadBack()
    {
        QWidget window;
        auto* layout = new QHBoxLayout(&window);
        std::array<VtkView*, 3> views{};
        std::array<vtkSmartPointer<vtkRenderer>, 3> renderers{};
        const std::array<QColor, 3> colours{QColor(200, 40, 40), QColor(40, 200, 40), QColor(40, 40, 200)};
        std::vector<std::string> order;
        struct RenderStart {
            std::vector<std::string>* order = nullptr;
            std::string name;
            void onStart(vtkObject*, unsigned long, void*) { order->push_back("render " + name); }
        };
        std::array<RenderStart, 3> starts{};
        for (std::size_t i = 0; i < views.size(); ++i) {
            views[i] = new VtkView(&window);
            views[i]->setRenderOnRequest(i != 2); // both kinds: drawn on change, and on every paint
            renderers[i] = vtkSmartPointer<vtkRenderer>::New();
            renderers[i]->SetBackground(colours[i].redF(), colours[i].greenF(), colours[i].blueF());
            const std::string name(1, static_cast<char>('A' + i));
            starts[i] = RenderStart{&order, name};
            renderers[i]->AddObserver(vtkCommand::StartEvent, &starts[i], &RenderStart::onStart);
            connect(views[i], &VtkView::frameRendered, &window, [&order, name] { order.push_back("read " + name); });
            views[i]->addRenderer(renderers[i]);
            layout->addWidget(views[i]);
        }
        window.resize(960, 240);
        window.show();
        QVERIFY(QTest::qWaitForWindowExposed(&window));
        QTRY_VERIFY(views[0]->frameCount() >= 1 && views[1]->frameCount() >= 1 && views[2]->frameCount() >= 1);
        QTest::qWait(50);
        std::array<std::uint64_t, 3> frames{};
        for (std::size_t i = 0; i < views.size(); ++i)
            frames[i] = views[i]->frameCount();
        order.clear();
        for (VtkView* v : views)
            v->requestRender();
        window.repaint(); // one window pass
        QCOMPARE(order.size(), std::size_t{6});
        for (std::size_t i = 0; i < 3; ++i)
            QVERIFY2(order[i].starts_with("render "), qPrintable(QString::fromStdString(order[i])));
        for (std::size_t i = 3; i < 6; ++i)
            QVERIFY2(order[i].starts_with("read "), qPrintable(QString::fromStdString(order[i])));
        for (std::size_t i = 0; i < views.size(); ++i) {
            QCOMPARE(views[i]->frameCount(), frames[i] + 1);
            // The picture on screen is this view's: its own background, nowhere another's.
            const QImage shown = views[i]->grab().toImage();
            const QRgb own = colours[i].rgb();
            const QColor centre = shown.pixelColor(shown.width() / 2, shown.height() / 2);
            QVERIFY2(std::abs(centre.red() - qRed(own)) + std::abs(centre.green() - qGreen(own)) +
                             std::abs(centre.blue() - qBlue(own)) <=
                         6,
                     qPrintable(QStringLiteral("view %1 shows %2").arg(i).arg(centre.name())));
        }
    }

    // Level of detail: a round part's polygon stays within half a pixel of the true outline and
    // has no more segments than that needs; the scenes draw a few thousand triangles (4476 and
    // 5048 now), not tens of thousands (36 x 18 per sphere before: about 18 thousand in the slave's
    // scene by the old resolutions' arithmetic, drawn twice with the close-up).
    void roundPartsHaveTheSegmentsAPixelNeeds()
    {
        for (double r : {1.0, 1.4, 3.6, 4.5, 10.0, 85.0}) {
            for (double scale :
                 {scene::kCloseUpMmPerPixel, scene::kSlaveViewMmPerPixel, scene::kMasterViewMmPerPixel}) {
                const int n = scene::segmentsFor(r, scale);
                const double sag = r * (1 - std::cos(kPi / n));
                QVERIFY(n % 2 == 0 && n >= 8 && n <= 64);
                if (n < 64) QVERIFY2(sag <= 0.5 * scale + 1e-12, qPrintable(QStringLiteral("r %1: %2").arg(r).arg(n)));
                if (n > 8) QVERIFY2(r * (1 - std::cos(kPi / (n - 2))) > 0.5 * scale, qPrintable(QString::number(n)));
            }
        }
        SlaveGeometry g = SlaveGeometry::defaults();
        SlaveScene slave(g, PhantomGeometry::defaults());
        MasterScene master(MasterGeometry::defaults());
        const std::size_t slaveTriangles = scene::triangleCount(slave.renderer());
        const std::size_t masterTriangles = scene::triangleCount(master.renderer());
        qInfo("triangles: slave %zu (close-up %zu), master %zu", slaveTriangles,
              scene::triangleCount(slave.closeUpRenderer()), masterTriangles);
        QVERIFY2(slaveTriangles < 6000, qPrintable(QString::number(slaveTriangles)));
        QVERIFY2(masterTriangles < 6500, qPrintable(QString::number(masterTriangles)));
    }

    void closeUpLeavesThePhantomInSight()
    {
        SlaveFixture f;
        QVERIFY(QTest::qWaitForWindowExposed(&f.view));
        const QImage img = f.view.grabImage();
        const PhantomGeometry ph = PhantomGeometry::defaults();
        QRect phantom;
        const double hw = ph.halfWidth * 1e3;
        for (double x : {-hw, hw})
            for (double y : {-hw, hw})
                for (double z : {ph.entryPoint.z() * 1e3, ph.bottom() * 1e3}) {
                    const QPoint p = project(f.scene.renderer(), Vec3(x, y, z), img);
                    phantom |= QRect(p, QSize(1, 1));
                }
        phantom &= img.rect();
        const auto& v = SlaveScene::kCloseUpViewport;
        const QRect inset(QPoint(int(v[0] * img.width()), int((1 - v[3]) * img.height())),
                          QPoint(int(v[2] * img.width()) - 1, int((1 - v[1]) * img.height()) - 1));
        const QRect covered = phantom & inset;
        const double fraction =
            double(covered.width()) * covered.height() / (double(phantom.width()) * phantom.height());
        QVERIFY2(fraction < 0.15, qPrintable(QString::number(fraction)));
        QVERIFY(double(inset.width()) * inset.height() < 0.1 * img.width() * img.height());
    }

    void masterOverlayIsClearOfTheHandle()
    {
        const MasterGeometry g = MasterGeometry::defaults();
        for (const QSize& size : {QSize(480, 400), QSize(380, 330), QSize(280, 220)}) {
            MasterScene scene(g);
            VtkView view;
            view.addRenderer(scene.renderer());
            view.resize(size);
            view.show();
            QVERIFY(QTest::qWaitForWindowExposed(&view));
            for (const Vec3& mu : {Vec3(0, 0, 0), Vec3(deg2rad(-7.6), deg2rad(-11), 0),
                                   Vec3(deg2rad(25), deg2rad(-20), deg2rad(35)), Vec3(deg2rad(-30), deg2rad(20), 0)}) {
                MasterViewState st;
                st.mu = mu;
                const auto ik = solveMasterInverse(g, mu);
                for (int i = 0; i < 4; ++i)
                    st.phi[i] = ik.phi[i];
                st.state = MasterHandleState::Held;
                scene.update(st);
                QTest::qWait(static_cast<int>(scene::TextRefresh::kInterval.count()) + 10);
                scene.update(st);
                const QImage img = view.grabImage();
                const QRect info = textRect(scene.infoActor(), scene.renderer(), img);
                QVERIFY2(img.rect().contains(info), qPrintable(rectText(info) + " in " + rectText(img.rect())));
                const auto ends = scene.shaftEnds();
                for (double f = 0; f <= 1.0; f += 0.02) {
                    const QPoint p = project(scene.renderer(), ends[0] + f * (ends[1] - ends[0]), img);
                    QVERIFY2(!info.contains(p), qPrintable(QStringLiteral("shaft at %1,%2 inside the text %3")
                                                               .arg(p.x())
                                                               .arg(p.y())
                                                               .arg(rectText(info))));
                }
            }
        }
    }

    void masterViewMovesAndShowsItsState()
    {
        const MasterGeometry g = MasterGeometry::defaults();
        MasterScene scene(g);
        VtkView view;
        view.addRenderer(scene.renderer());
        view.resize(480, 400);
        view.show();
        QVERIFY(QTest::qWaitForWindowExposed(&view));

        MasterViewState home;
        const auto homeIk = solveMasterInverse(g, home.mu);
        QCOMPARE(homeIk.status, MasterIkStatus::Ok);
        for (int i = 0; i < 4; ++i)
            home.phi[i] = homeIk.phi[i];
        scene.update(home);
        const QImage free = view.grabImage();
        QVERIFY(distinctColours(free) > 150);

        MasterViewState tilted = home;
        tilted.mu = Vec3(deg2rad(25), deg2rad(-20), deg2rad(35));
        const auto ik = solveMasterInverse(g, tilted.mu);
        QCOMPARE(ik.status, MasterIkStatus::Ok);
        for (int i = 0; i < 4; ++i)
            tilted.phi[i] = ik.phi[i];
        tilted.handlePosition = 0.090;
        scene.update(tilted);
        const QImage moved = view.grabImage();
        QVERIFY2(differingPixels(free, moved) > 2000, qPrintable(QString::number(differingPixels(free, moved))));

        const auto heldGreen = [&](QColor c) {
            return c.green() > 110 && c.green() > 1.6 * c.red() && c.green() > 1.5 * c.blue();
        };
        const int greenWhenFree = countPixels(moved, heldGreen);
        tilted.state = MasterHandleState::Held;
        scene.update(tilted);
        const int greenWhenHeld = countPixels(view.grabImage(), heldGreen);
        QVERIFY2(greenWhenHeld > greenWhenFree + 300,
                 qPrintable(QStringLiteral("%1 -> %2").arg(greenWhenFree).arg(greenWhenHeld)));
        QVERIFY(scene.overlayText().find("held") != std::string::npos);
        tilted.state = MasterHandleState::AtLimit;
        scene.update(tilted);
        QVERIFY(scene.overlayText().find("at a limit") != std::string::npos);
    }
};

int main(int argc, char** argv)
{
    setDefaultSurfaceFormat(); // before QApplication (design/QT_VTK.md)
    QApplication app(argc, argv);
    TestUiGlViews test;
    QTEST_SET_MAIN_SOURCE_PATH
    return QTest::qExec(&test, argc, argv);
}
#include "tst_ui_gl_views.moc"
