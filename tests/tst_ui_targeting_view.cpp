// The targeting view (ui/targeting_view) painted offscreen into a QImage: the target's dot, the
// arrow and the tolerance circle are at the pixels the guidance maths says (not just "something
// was drawn"), the arrow points the way of the key to press, the depth bar fills to the depth,
// the accessible names of the contract, the line under the view.
#include "app/console/guidance.hpp"
#include "ui/targeting_view.hpp"

#include <QApplication>
#include <QImage>
#include <QLabel>
#include <QPainter>
#include <QRegularExpression>
#include <QtTest>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

bool near(QColor c, unsigned argb, int tolerance = 40)
{
    const QColor e = QColor::fromRgba(argb);
    return std::abs(c.red() - e.red()) + std::abs(c.green() - e.green()) + std::abs(c.blue() - e.blue()) <= tolerance;
}

/// Centroid of the pixels of a colour (x, y; -1 if none) and their count.
std::pair<QPointF, int> centroid(const QImage& img, unsigned argb, QRect area = {})
{
    if (area.isNull()) area = img.rect();
    double sx = 0, sy = 0;
    int n = 0;
    for (int y = std::max(0, area.top()); y <= std::min(img.height() - 1, area.bottom()); ++y)
        for (int x = std::max(0, area.left()); x <= std::min(img.width() - 1, area.right()); ++x)
            if (near(img.pixelColor(x, y), argb)) {
                sx += x;
                sy += y;
                ++n;
            }
    return {n ? QPointF(sx / n, sy / n) : QPointF(-1, -1), n};
}

GuidanceViewState aligning(const Vec3& targetMm, double depthMm = 0, const Vec3& slaveMu = Vec3::Zero())
{
    GuidanceViewState s;
    GuidanceInput in;
    in.target = targetMm * 1e-3;
    in.depth = depthMm * 1e-3;
    in.slaveMu = slaveMu;
    in.masterMu = 2 * slaveMu; // engaged from home: the master is the slave's image
    s.guidance = computeGuidance(in, s.params);
    s.mode = GuidanceMode::Aligning;
    s.depth = in.depth;
    s.line = guidanceLine(s.guidance, s.params);
    return s;
}

QImage render(const GuidanceViewState& s, QSize size)
{
    QImage img(size, QImage::Format_ARGB32);
    img.fill(Qt::black);
    QPainter p(&img);
    paintTargeting(p, s, size);
    return img;
}

} // namespace

class TestUiTargetingView : public QObject {
    Q_OBJECT
private slots:
    void dotAndArrowWhereTheMathsSays()
    {
        for (const QSize& size : {QSize(300, 240), QSize(180, 150), QSize(420, 260)}) {
            // Target 10 mm to +x and 8 mm to -y at 60 mm: tilt LEFT and FORWARD (app/console/guidance).
            const GuidanceViewState s = aligning(Vec3(10, -8, -60));
            const Guidance& g = s.guidance;
            QVERIFY(g.right < 0 && g.forward > 0);
            const TargetingLayout l = targetingLayout(s, size);
            QVERIFY(l.showTarget && l.showArrow && !l.dotOutside);
            // Independently of the layout: the dot's offset from the crosshair is the lateral
            // offset scaled to the range, along (right, forward) with screen y down.
            const double px = g.lateralOffset * 1e3 / l.rangeMm * l.radius;
            const QPointF expected = l.centre + QPointF(g.right, -g.forward) / std::hypot(g.right, g.forward) * px;
            QVERIFY2(QLineF(expected, l.dot).length() < 1e-9,
                     qPrintable(QStringLiteral("%1").arg(QLineF(expected, l.dot).length())));
            QVERIFY(l.dot.x() < l.centre.x() && l.dot.y() < l.centre.y()); // up-left: Up and Left keys

            const QImage img = render(s, size);
            const auto [dot, dotPixels] = centroid(img, targeting_colors::kTargetFar);
            QVERIFY2(dotPixels > 50, qPrintable(QString::number(dotPixels)));
            QVERIFY2(QLineF(dot, l.dot).length() < 1.5, qPrintable(QStringLiteral("dot at %1,%2, expected %3,%4")
                                                                       .arg(dot.x())
                                                                       .arg(dot.y())
                                                                       .arg(l.dot.x())
                                                                       .arg(l.dot.y())));
            // The arrow: on the segment from the crosshair to the dot, and not on the opposite side.
            const QPointF along = l.centre + 0.45 * (l.dot - l.centre);
            const QPointF opposite = l.centre - 0.45 * (l.dot - l.centre);
            QVERIFY(near(img.pixelColor(along.toPoint()), targeting_colors::kArrow, 90));
            QVERIFY(!near(img.pixelColor(opposite.toPoint()), targeting_colors::kArrow, 90));
            const auto [arrow, arrowPixels] = centroid(img, targeting_colors::kArrow, l.plot.toRect());
            QVERIFY(arrowPixels > 30);
            // Its pixels lean the way of the dot (the "tilt" text beside it is arrow-coloured too).
            QVERIFY(arrow.x() < l.centre.x() && arrow.y() < l.centre.y());
        }
    }

    void toleranceCircleAtItsRadius()
    {
        const GuidanceViewState s = aligning(Vec3(3, 0, -50));
        const QSize size(300, 240);
        const TargetingLayout l = targetingLayout(s, size);
        QCOMPARE(l.rangeMm, 5.0); // 1.25 x 3 mm -> the 5 mm range
        QVERIFY(std::abs(l.toleranceRadius - s.guidance.toleranceRadius * 1e3 / 5.0 * l.radius) < 1e-9);
        const QImage img = render(s, size);
        int onCircle = 0, inside = 0;
        for (int a = 0; a < 360; ++a) {
            const double t = deg2rad(a);
            for (double dr : {-0.7, 0.0, 0.7}) {
                const QPointF p = l.centre + (l.toleranceRadius + dr) * QPointF(std::cos(t), std::sin(t));
                if (near(img.pixelColor(p.toPoint()), targeting_colors::kTolerance, 90)) ++onCircle;
            }
            const QPointF q = l.centre + 0.5 * l.toleranceRadius * QPointF(std::cos(t), std::sin(t));
            if (near(img.pixelColor(q.toPoint()), targeting_colors::kTolerance, 60)) ++inside;
        }
        QVERIFY2(onCircle > 200, qPrintable(QString::number(onCircle))); // dashed: about half the way round
        QCOMPARE(inside, 0);
    }

    void alignedShowsAGreenDotAndNoArrow()
    {
        GuidanceViewState s = aligning(Vec3(0.3, 0.2, -60));
        QVERIFY(s.guidance.aligned);
        QVERIFY(QString::fromStdString(s.line).startsWith(QStringLiteral("Aligned")));
        const QImage img = render(s, QSize(300, 240));
        const TargetingLayout l = targetingLayout(s, QSize(300, 240));
        QVERIFY(!l.showArrow);
        QCOMPARE(centroid(img, targeting_colors::kArrow).second, 0);
        QCOMPARE(centroid(img, targeting_colors::kTargetFar, l.plot.toRect()).second, 0);
        const auto [dot, n] =
            centroid(img, targeting_colors::kTargetAligned, QRectF(l.dot - QPointF(7, 7), QSizeF(14, 14)).toRect());
        QVERIFY(n > 50);
        QVERIFY(QLineF(dot, l.dot).length() < 1.5);
    }

    void notEngagedShowsTheTargetButNoAdvice()
    {
        GuidanceViewState s = aligning(Vec3(10, -8, -60));
        s.mode = GuidanceMode::NotEngaged;
        const QImage img = render(s, QSize(300, 240));
        QCOMPARE(centroid(img, targeting_colors::kArrow).second, 0);
        QVERIFY(centroid(img, targeting_colors::kTargetFar).second > 50);
        s.mode = GuidanceMode::NoTarget;
        const QImage none = render(s, QSize(300, 240));
        QCOMPARE(centroid(none, targeting_colors::kTargetFar).second, 0);
    }

    void depthBarFillsToTheDepth()
    {
        const GuidanceViewState s = aligning(Vec3(0, 0, -60), 30);
        const QSize size(300, 240);
        const TargetingLayout l = targetingLayout(s, size);
        QCOMPARE(l.depthFraction, 0.5);
        const QImage img = render(s, size);
        const QRectF bar = l.depthBar;
        const QPoint filled(bar.center().x(), bar.top() + 0.25 * bar.height());
        const QPoint empty(bar.center().x(), bar.top() + 0.75 * bar.height());
        QVERIFY(near(img.pixelColor(filled), targeting_colors::kDepth));
        QVERIFY(!near(img.pixelColor(empty), targeting_colors::kDepth));
    }

    void farTargetSitsOnTheRim()
    {
        // A target far off (beyond the largest range is impossible at 25 deg; use a big offset
        // against a small range by aligning nearly): the dot stays inside the plot either way.
        const GuidanceViewState s = aligning(Vec3(40, 30, -60));
        const TargetingLayout l = targetingLayout(s, QSize(300, 240));
        QVERIFY(QLineF(l.centre, l.dot).length() <= l.radius + 1e-9);
        QVERIFY(l.plot.contains(l.dot));
    }

    void captionNeverCoversTheForwardLabel()
    {
        // The state's word (top left, bold) and "fwd" (top of the plot, right of its axis) met in a
        // narrow view: "Orientation locked" ran over "fwd". Where they would meet, "fwd" moves under it.
        GuidanceViewState s = aligning(Vec3(10, 5, -60));
        const QFont font = QApplication::font();
        int moved = 0;
        for (const GuidanceMode mode : {GuidanceMode::NoTarget, GuidanceMode::NotEngaged, GuidanceMode::Aligning,
                                        GuidanceMode::Locked, GuidanceMode::Clutch, GuidanceMode::Stopped})
            for (int w = 120; w <= 520; w += 20)
                for (int h : {100, 160, 240, 400}) {
                    s.mode = mode;
                    const TargetingLayout l = targetingLayout(s, QSize(w, h), font);
                    const QString where = QStringLiteral("mode %1, %2x%3").arg(int(mode)).arg(w).arg(h);
                    QVERIFY2(!l.caption.isEmpty() && !l.forwardLabel.isEmpty(), qPrintable(where));
                    QVERIFY2(!l.caption.intersects(l.forwardLabel), qPrintable(where));
                    QVERIFY2(l.forwardLabel.left() > l.centre.x(), qPrintable(where)); // still beside its axis
                    moved += l.forwardLabel.top() > l.plot.top() ? 1 : 0;
                }
        QVERIFY(moved > 0); // the narrow sizes did meet: the check above is not vacuous
        // What is painted is the layout: the caption's pixels and the label's are where it says.
        s.mode = GuidanceMode::Locked;
        const QSize size(200, 160);
        const TargetingLayout l = targetingLayout(s, size, font);
        QVERIFY(l.forwardLabel.top() > l.plot.top());
        QImage img(size, QImage::Format_ARGB32);
        img.fill(Qt::black);
        {
            QPainter p(&img);
            p.setFont(font);
            paintTargeting(p, s, size);
        }
        QVERIFY(centroid(img, 0xffebeef2, l.caption.toAlignedRect()).second > 20);     // the caption's white
        QVERIFY(centroid(img, 0xffc8ccd2, l.forwardLabel.toAlignedRect()).second > 5); // the label's grey
    }

    void panelNamesAndLine()
    {
        TargetingPanel panel;
        panel.resize(300, 280);
        const GuidanceViewState s = aligning(Vec3(10, -8, -60));
        panel.setState(s);
        QCOMPARE(panel.view()->accessibleName(), QStringLiteral("Targeting view"));
        QCOMPARE(panel.line()->accessibleName(), QStringLiteral("Alignment guidance"));
        QCOMPARE(panel.line()->text(), QString::fromStdString(s.line));
        QVERIFY(panel.line()->text().contains(
            QRegularExpression(QStringLiteral("^Tilt left [0-9]+\\.[0-9]\u00b0 and forward [0-9]+\\.[0-9]\u00b0"))));
        // The widget paints what paintTargeting paints.
        panel.show();
        QImage grabbed(panel.view()->size(), QImage::Format_ARGB32);
        panel.view()->render(&grabbed);
        const TargetingLayout l = targetingLayout(s, panel.view()->size());
        QVERIFY(QLineF(centroid(grabbed, targeting_colors::kTargetFar).first, l.dot).length() < 1.5);
    }
};

QTEST_MAIN(TestUiTargetingView)
#include "tst_ui_targeting_view.moc"
