// ui/report/layout (target needlesteer_report, Qt Gui only): the page flow carries text over
// pages in order with every page's header and number, a block that does not fit starts a new
// page, the cursor never runs into the bottom margin; nice ticks and padded ranges; a plot maps
// its range onto its frame. Read back with pdftotext, page by page.
#include "ui/report/layout.hpp"

#include <QPdfWriter>
#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>

using namespace ns::ui::report;

namespace {

QStringList pdfPages(const QString& pdf)
{
    QProcess p;
    p.start("pdftotext", {"-layout", pdf, "-"});
    if (!p.waitForFinished(60000) || p.exitCode() != 0) return {};
    QStringList pages = QString::fromUtf8(p.readAllStandardOutput()).split(QChar('\f'));
    if (!pages.isEmpty() && pages.last().trimmed().isEmpty()) pages.removeLast();
    return pages;
}

struct PdfDoc {
    explicit PdfDoc(const QString& path) : writer(path)
    {
        writer.setPageSize(QPageSize(QPageSize::A4));
        writer.setPageMargins(QMarginsF(0, 0, 0, 0), QPageLayout::Millimeter);
        writer.setResolution(300);
        painter.begin(&writer);
    }
    QPdfWriter writer;
    QPainter painter;
};

} // namespace

class TestReportLayout : public QObject {
    Q_OBJECT
private:
    QTemporaryDir dir_;

private slots:
    void paragraphsFlowOverPagesInOrder()
    {
        const QString pdf = dir_.filePath("flow.pdf");
        int pages = 0;
        {
            PdfDoc d(pdf);
            Doc doc(d.writer, d.painter, "Flow test header");
            doc.heading("Flowing text");
            for (int i = 1; i <= 60; ++i) {
                const QString text = QString("Paragraph P%1Q: ").arg(i, 3, 10, QChar('0')) +
                                     QString("words that wrap over several lines of the page ").repeated(10);
                const double before = doc.y;
                const int pageBefore = doc.pages();
                const double h = doc.paragraph(text, 9);
                QVERIFY(h > 9); // several lines (9 pt is about 4 mm a line)
                QVERIFY2(doc.y <= kPageH - kBottom + 1.5, qPrintable(QString::number(doc.y)));
                // A paragraph that does not fit starts the next page at the top margin.
                if (doc.pages() != pageBefore) {
                    QCOMPARE(doc.pages(), pageBefore + 1);
                    QVERIFY(before + h > kPageH - kBottom);
                    QVERIFY(std::abs(doc.y - (kTop + h + 1.5)) < 1e-9);
                }
            }
            pages = doc.pages();
            d.painter.end();
        }
        QVERIFY2(pages >= 4, qPrintable(QString::number(pages)));
        const QStringList text = pdfPages(pdf);
        QCOMPARE(text.size(), pages);
        int next = 1;
        for (int k = 0; k < pages; ++k) {
            QVERIFY(text[k].contains("Flow test header"));
            QVERIFY2(text[k].contains(QString("page %1").arg(k + 1)), qPrintable(text[k].right(200)));
            // Each paragraph whole on one page, in order, none lost.
            const QRegularExpression tag("P(\\d{3})Q");
            for (auto it = tag.globalMatch(text[k]); it.hasNext();) {
                const int i = it.next().captured(1).toInt();
                QCOMPARE(i, next);
                ++next;
            }
        }
        QCOMPARE(next, 61);
    }

    void ensureKeepsABlockTogether()
    {
        PdfDoc d(dir_.filePath("ensure.pdf"));
        Doc doc(d.writer, d.painter, "h");
        doc.y = kPageH - kBottom - 10;
        doc.ensure(9.9);
        QCOMPARE(doc.pages(), 1);
        doc.ensure(10.1);
        QCOMPARE(doc.pages(), 2);
        QCOMPARE(doc.y, kTop);
        // Key/value rows flow too: 80 rows do not fit on one page.
        std::vector<std::pair<QString, QString>> rows;
        for (int i = 0; i < 80; ++i)
            rows.emplace_back(QString("key %1").arg(i), QString("value %1").arg(i));
        doc.keyValues(rows);
        QVERIFY(doc.pages() >= 3);
        QVERIFY(doc.y <= kPageH - kBottom + 2);
        d.painter.end();
    }

    void ticksAndRanges()
    {
        QCOMPARE(tickStep(10, 5), 2.0);
        QCOMPARE(tickStep(1, 5), 0.2);
        QCOMPARE(tickStep(700, 6), 100.0);
        QCOMPARE(tickStep(0, 5), 1.0);
        Range r;
        QVERIFY(!r.valid());
        r.add(std::numeric_limits<double>::quiet_NaN());
        QVERIFY(!r.valid());
        r.add(0);
        r.add(9.3);
        const Range p = r.padded(1);
        QCOMPARE(p.lo, 0.0); // a range from zero stays at zero
        QVERIFY(p.hi >= 9.3 * 1.05 && p.hi <= 12);
        Range flat;
        flat.add(5);
        const Range f = flat.padded(2);
        QVERIFY(f.lo <= 4 && f.hi >= 6);
        QCOMPARE(num(2.345, 1), QString("2.3"));
        QCOMPARE(duration(125), QString("2 min 5.0 s (125.0 s)"));
    }

    void plotMapsItsRangeOntoItsFrame()
    {
        PdfDoc d(dir_.filePath("plot.pdf"));
        Doc doc(d.writer, d.painter, "h");
        Plot plot(doc, kLeft, doc.y, kContentW, 80, Range{0, 10}, Range{-1, 1}, "t", "x", "y");
        const QRectF& a = plot.area();
        QCOMPARE(plot.map(0, -1), a.bottomLeft());
        QCOMPARE(plot.map(10, 1), a.topRight());
        QCOMPARE(plot.map(5, 0), a.center());
        d.painter.end();
    }
};

QTEST_MAIN(TestReportLayout)
#include "tst_report_layout.moc"
