// The diagnostics dock offscreen: the frame decoder's words for every frame type of the rig's
// protocol (malformed ones included), the frame monitor table's counts, rates, order, data and
// ages, the loop timing bins and their labels, and the panel and status panel on the simulated
// rig: frame rows at their real rates, the buses' counters and measured load (against the
// configured traffic's prediction), node states, the EMCY history after a drive fault, and a
// trace started and stopped at run time that reads back as candump.
#include "app/console/console_controller.hpp"
#include "hardware/can/bus_load.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/can/candump_log.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/rig/frame_decoder.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/diagnostics_panel.hpp"
#include "ui/status_panel.hpp"

#include <QDir>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QTableView>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTimeZone>
#include <QTreeWidget>
#include <QtTest>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;
namespace co = ns::canopen;

namespace {

Json config()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value();
}

can::MonitorRecord record(std::uint8_t bus, const can::CanFrame& f, bool tx, std::int64_t t)
{
    can::CanFrame g = f;
    g.timestampNs = t;
    return can::makeMonitorRecord(g, bus, tx);
}

bool contains(const std::string& text, const std::string& part)
{
    return text.find(part) != std::string::npos;
}

} // namespace

class TestUiDiagnostics : public QObject {
    Q_OBJECT
private slots:
    void decodesEveryFrameOfTheProtocol()
    {
        const rig::RigLayout l = rig::RigLayout::fromJson(config());
        auto d = rig::decodeFrame(l, 0, co::encodeSync());
        QCOMPARE(d.what, std::string("SYNC"));
        QVERIFY(!d.malformed);

        d = rig::decodeFrame(l, 1, co::encodeNmt(co::NmtCommand::Start, 0x11));
        QCOMPARE(d.meaning, std::string("start slave-leg-1"));
        d = rig::decodeFrame(l, 1, co::encodeNmt(co::NmtCommand::ResetCommunication, 0));
        QCOMPARE(d.meaning, std::string("reset communication all nodes"));

        d = rig::decodeFrame(l, 1, co::encodeHeartbeat(0x13, co::NmtWireState::Operational));
        QCOMPARE(d.what, std::string("heartbeat slave-leg-3"));
        QCOMPARE(d.meaning, std::string(co::toString(co::NmtWireState::Operational)));
        QCOMPARE(int(d.node), int(RigNode::SlaveLeg3));
        d = rig::decodeFrame(l, 0, co::encodeHeartbeat(0x7F, co::NmtWireState::Operational));
        QCOMPARE(d.what, std::string("heartbeat console"));

        co::Emcy e;
        e.errorCode = 0x8611;
        e.errorRegister = 0x81;
        d = rig::decodeFrame(l, 1, co::encodeEmcy(0x15, e));
        QCOMPARE(d.what, std::string("EMCY needle-drive"));
        QVERIFY2(contains(d.meaning, "0x8611") && contains(d.meaning, co::describeEmcy(0x8611)) &&
                     contains(d.meaning, "0x81"),
                 d.meaning.c_str());

        d = rig::decodeFrame(l, 1,
                             co::encodeDriveTpdo(0x11, {co::statuswordFor(co::Cia402State::OperationEnabled), 12345}));
        QCOMPARE(d.what, std::string("TPDO1 slave-leg-1"));
        QVERIFY2(contains(d.meaning, "12.345 mm") &&
                     contains(d.meaning, co::toString(co::Cia402State::OperationEnabled)),
                 d.meaning.c_str());
        d = rig::decodeFrame(l, 0, co::encodeDriveTpdo(0x02, {0, 131072 / 4})); // a quarter turn
        QVERIFY2(contains(d.meaning, "90.000 deg"), d.meaning.c_str());
        d = rig::decodeFrame(l, 1, co::encodeForceTpdo(0x16, {1500, co::kForceOverloadBit | 0x0700}));
        QVERIFY2(contains(d.meaning, "1.500 N") && contains(d.meaning, "OVERLOAD") && contains(d.meaning, "counter 7"),
                 d.meaning.c_str());

        d = rig::decodeFrame(l, 1, co::encodeCspRpdo(0x12, {0x000F, -2000}));
        QCOMPARE(d.what, std::string("RPDO1 slave-leg-2"));
        QVERIFY2(contains(d.meaning, "control 0x000F") && contains(d.meaning, "-2.000 mm"), d.meaning.c_str());
        d = rig::decodeFrame(l, 0, co::encodeCstRpdo(0x05, {0x000F, 500})); // half of 0.1 N m, 10 mm pinion
        QVERIFY2(contains(d.meaning, "0.0500 N m") && contains(d.meaning, "5.000 N on the handle"), d.meaning.c_str());

        co::Sdo abort;
        abort.kind = co::SdoKind::Abort;
        abort.index = 0x6060;
        abort.data = 0x06090011;
        d = rig::decodeFrame(l, 1, co::encodeSdoResponse(0x11, abort));
        QCOMPARE(int(d.kind), int(rig::FrameKind::SdoResponse));
        QVERIFY2(contains(d.meaning, "0x6060") && contains(d.meaning, co::describeSdoAbort(0x06090011)),
                 d.meaning.c_str());
        co::Sdo write;
        write.kind = co::SdoKind::InitiateDownload;
        write.index = 0x1017;
        write.data = 20;
        write.size = 2;
        d = rig::decodeFrame(l, 1, co::encodeSdoRequest(0x14, write));
        QCOMPARE(d.what, std::string("SDO to slave-leg-4"));
        QVERIFY2(contains(d.meaning, "write 0x1017:0 = 20"), d.meaning.c_str());

        // Malformed: a TPDO of 3 bytes, an RPDO to the force sensor, a heartbeat with 2 bytes.
        d = rig::decodeFrame(l, 1, can::CanFrame::make(0x191, {1, 2, 3}));
        QVERIFY(d.malformed);
        QVERIFY2(contains(d.meaning, "malformed drive TPDO (3 bytes"), d.meaning.c_str());
        d = rig::decodeFrame(l, 1, co::encodeCspRpdo(0x16, {0, 0}));
        QVERIFY(d.malformed);
        d = rig::decodeFrame(l, 1, can::CanFrame::make(0x711, {5, 0}));
        QVERIFY(d.malformed);

        d = rig::decodeFrame(l, 0, can::makeErrorFrame(can::err::kBusOff));
        QCOMPARE(int(d.kind), int(rig::FrameKind::ErrorFrame));
        QVERIFY2(contains(d.meaning, "bus-off"), d.meaning.c_str());
        d = rig::decodeFrame(l, 0, can::CanFrame::make(0x3F3, {1}));
        QCOMPARE(int(d.kind), int(rig::FrameKind::Unknown));
    }

    void monitorTableCountsRatesAndOrders()
    {
        FrameMonitorModel m(rig::RigLayout::fromJson(config()));
        std::vector<can::MonitorRecord> r;
        const std::int64_t s = 1'000'000'000;
        const auto tpdo = co::encodeDriveTpdo(0x11, {0x0637, 100000});
        for (int i = 0; i <= 100; ++i) // 100 Hz for 1 s
            r.push_back(record(1, tpdo, false, s + i * 10'000'000LL));
        r.push_back(record(0, co::encodeSync(), true, s));
        r.push_back(record(1, co::encodeSync(), true, s));
        r.push_back(record(1, can::CanFrame::make(0x192, {1, 2, 3}), false, s + 500'000'000)); // malformed
        m.addRecords(r.data(), r.size());
        QCOMPARE(m.rowCount(), 4);
        QCOMPARE(m.recordsSeen(), std::uint64_t(r.size()));
        // Ordered by bus, then identifier, then direction.
        QCOMPARE(m.find(0, 0x080, true), 0);
        QCOMPARE(m.find(1, 0x080, true), 1);
        QCOMPARE(m.find(1, 0x191, false), 2);
        QCOMPARE(m.find(1, 0x192, false), 3);
        const int row = m.find(1, 0x191, false);
        QCOMPARE(m.find(1, 0x191, true), -1);
        m.refresh(2 * s);
        QCOMPARE(m.rows()[std::size_t(row)].count, std::uint64_t(101));
        QCOMPARE(m.rows()[std::size_t(row)].rateHz, 100.0);
        QCOMPARE(m.data(m.index(row, FrameMonitorModel::Data)).toString(), QStringLiteral("37 06 A0 86 01 00"));
        QCOMPARE(m.data(m.index(row, FrameMonitorModel::Direction)).toString(), QStringLiteral("in"));
        QCOMPARE(m.data(m.index(row, FrameMonitorModel::Bus)).toString(), QStringLiteral("slave"));
        QCOMPARE(m.data(m.index(row, FrameMonitorModel::Id)).toString(), QStringLiteral("191"));
        QCOMPARE(m.data(m.index(row, FrameMonitorModel::Age)).toString(), QStringLiteral("0.0"));
        QVERIFY(m.data(m.index(row, FrameMonitorModel::Meaning)).toString().contains(QStringLiteral("100.000 mm")));
        QVERIFY(!m.rows()[std::size_t(row)].decoded.malformed);
        QVERIFY(!m.data(m.index(row, FrameMonitorModel::Meaning), Qt::ForegroundRole).isValid());
        // A 3-byte TPDO is shown as malformed, in red.
        const int bad = m.find(1, 0x192, false);
        QVERIFY(m.rows()[std::size_t(bad)].decoded.malformed);
        QCOMPARE(m.rows()[std::size_t(bad)].malformed, std::uint64_t(1));
        QVERIFY(m.data(m.index(bad, FrameMonitorModel::Meaning))
                    .toString()
                    .startsWith(QStringLiteral("TPDO1 slave-leg-2: malformed drive TPDO (3 bytes")));
        QCOMPARE(m.data(m.index(bad, FrameMonitorModel::Meaning), Qt::ForegroundRole).value<QBrush>().color(),
                 QColor(200, 30, 30));

        // Next second at 50 Hz; age grows while a row is silent.
        r.clear();
        for (int i = 1; i <= 50; ++i)
            r.push_back(record(1, tpdo, false, 2 * s + i * 20'000'000LL));
        m.addRecords(r.data(), r.size());
        m.refresh(3 * s + 250'000'000);
        QCOMPARE(m.rows()[std::size_t(row)].rateHz, 50.0 / 1.25);
        QCOMPARE(m.data(m.index(row, FrameMonitorModel::Age)).toString(), QStringLiteral("250.0"));
        QCOMPARE(m.rows()[0].rateHz, 0.0); // one SYNC only
        m.clear();
        QCOMPARE(m.rowCount(), 0);
    }

    void timingBinsAndHistogram()
    {
        QCOMPARE(TimingBins::binOf(-5), std::size_t(0));
        QCOMPARE(TimingBins::binOf(4'999), std::size_t(0));
        QCOMPARE(TimingBins::binOf(5'000), std::size_t(1));
        QCOMPARE(TimingBins::binOf(99'999), std::size_t(4));
        QCOMPARE(TimingBins::binOf(100'000), std::size_t(5));
        QCOMPARE(TimingBins::binOf(10'000'000), kTimingBins - 1);
        QCOMPARE(TimingBins::binOf(std::int64_t(1) << 40), kTimingBins - 1);
        QCOMPARE(timingBinLabel(0), QStringLiteral("< 5 us"));
        QCOMPARE(timingBinLabel(5), QStringLiteral("100 us - 200 us"));
        QCOMPARE(timingBinLabel(kTimingBins - 1), QStringLiteral(">= 10 ms"));

        LoopStats st;
        const std::int64_t p = 1'000'000;
        for (int i = 0; i < 1000; ++i) {
            const std::int64_t deadline = i * p;
            const std::int64_t late = i % 100 == 0 ? 3'000'000 : 30'000; // 10 late by 3 ms, 990 by 30 us
            st.recordCycle({deadline, deadline + late, deadline + late + 150'000, p, 3});
        }
        const LoopStatsSummary sum = st.summary();
        QCOMPARE(sum.periodErrorBins.total(), std::uint64_t(1000));
        QCOMPARE(sum.periodErrorBins.count[TimingBins::binOf(30'000)], std::uint64_t(990));
        QCOMPARE(sum.periodErrorBins.count[TimingBins::binOf(3'000'000)], std::uint64_t(10));
        QCOMPARE(sum.computeTimeBins.count[TimingBins::binOf(150'000)], std::uint64_t(1000));

        TimingHistogramView view;
        view.resize(560, 220);
        view.setBins(sum.periodErrorBins, sum.computeTimeBins);
        QCOMPARE(view.periodError().count[TimingBins::binOf(3'000'000)], std::uint64_t(10));
        const QImage image = view.grab().toImage();
        // The tallest bar (990 cycles of period error in the 20-50 us slot) is drawn in its colour,
        // as high as 990 is on the log axis whose top tick is 1000.
        const QRectF area = view.plotArea();
        const double slot = area.width() / double(kTimingBins);
        const int x = int(area.left() + slot * double(TimingBins::binOf(30'000)) + slot * 0.3);
        int blueTop = -1;
        for (int y = 0; y < image.height() && blueTop < 0; ++y)
            if (image.pixelColor(x, y) == QColor(40, 110, 200)) blueTop = y;
        QVERIFY(blueTop >= 0);
        const double expectedTop = area.bottom() - area.height() * histogramHeight(990, 1000);
        QVERIFY2(std::abs(blueTop - expectedTop) <= 2, qPrintable(QString::number(blueTop)));

        // The y axis has numbers: 0, 1, 10, 100, 1k cycles with their share of the 1000 cycles,
        // drawn left and right of the plot (text pixels there), and titles on both axes.
        const std::vector<HistogramTick> ticks = view.ticks();
        QStringList labels, percents;
        for (const auto& t : ticks) {
            labels << t.label;
            percents << t.percent;
        }
        QCOMPARE(labels, (QStringList{"0", "1", "10", "100", "1k"}));
        QCOMPARE(percents, (QStringList{"0 %", "0.1 %", "1 %", "10 %", "100 %"}));
        const auto inkIn = [&](const QRect& r) {
            int ink = 0;
            const QColor base = view.palette().base().color();
            for (int yy = r.top(); yy <= r.bottom(); ++yy)
                for (int xx = r.left(); xx <= r.right(); ++xx)
                    ink += image.pixelColor(xx, yy) != base;
            return ink;
        };
        const int tickY = int(area.bottom() - area.height() * histogramHeight(100, 1000));
        const int fh = view.fontMetrics().height();
        QVERIFY(inkIn(QRect(int(area.left()) - 30, tickY - fh / 2, 26, fh)) > 10); // "100"
        QVERIFY(inkIn(QRect(int(area.right()) + 4, tickY - fh / 2, 30, fh)) > 10); // "10 %"
        QVERIFY(inkIn(QRect(0, int(area.top()), fh, int(area.height()))) > 30);    // the y title
        QVERIFY(!TimingHistogramView::yAxisTitle().isEmpty() && !TimingHistogramView::xAxisTitle().isEmpty());
        QVERIFY(view.accessibleDescription().contains(TimingHistogramView::yAxisTitle()));
        // Small and large counts.
        QCOMPARE(histogramTicks(0, 0).back().label, QStringLiteral("10"));
        QCOMPARE(histogramTicks(0, 0).back().percent, QString());
        QCOMPARE(histogramTicks(2'500'000, 3'000'000).back().label, QStringLiteral("10M"));
        QCOMPARE(histogramHeight(0, 1000), 0.0);
        QCOMPARE(histogramHeight(1000, 1000), 1.0);

        QCOMPARE(errorClassNames(0), QStringLiteral("none"));
        QCOMPARE(errorClassNames(can::err::kNoAck | can::err::kBusOff), QStringLiteral("no ACK, bus-off"));
    }

    void panelOnTheSimulatedRig()
    {
        const Json cfg = config();
        const auto stackOwner =
            ns::test::valueOf(sim::SimStack::create(cfg)); // simulated time: as fast as possible, deterministic
        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        QTemporaryDir dir;
        const QString tracePath = dir.filePath(QStringLiteral("panel.log"));

        DiagnosticsPanel panel;
        panel.resize(900, 600);
        panel.attach(&stack.consoleStack());
        QVERIFY(panel.startTrace(tracePath));
        QVERIFY2(panel.traceStatusText().contains(tracePath), qPrintable(panel.traceStatusText()));

        constexpr std::uint64_t kCycles = 1500; // 1.5 s of bus time
        std::uint64_t n = 0;
        stack.setWorldHook([&](double) {
            if (n == 700) {
                if (!stack.simRig().inject("drive-fault:needle-drive").ok()) // the drive sends an EMCY
                    qFatal("drive-fault:needle-drive not injected");
            }
        });
        stack.loop().setAfterCycle([&](const CycleInfo&) {
            if (++n == kCycles) stack.loop().requestStop();
        });
        stack.start();
        stack.loop().join();
        const ControlSnapshot snap = stack.loop().snapshot();
        panel.update(snap); // hidden: the ring is drained and the EMCYs kept; the tables wait
        QCOMPARE(panel.busTable()->rowCount(), 0);
        QVERIFY(panel.emcyList()->topLevelItemCount() >= 1);
        panel.show(); // shown: up to date with the latest snapshot at once
        QCOMPARE(panel.busTable()->rowCount(), 2);
        panel.stopTrace();

        // The frame table: SYNC out on both buses at the control rate, heartbeats at 50 Hz.
        FrameMonitorModel& m = panel.monitor();
        QCOMPARE(stack.consoleStack().frameMonitor().overflowCount(), std::uint64_t(0));
        const int sync = m.find(0, 0x080, true);
        QVERIFY(sync >= 0);
        const auto& syncRow = m.rows()[std::size_t(sync)];
        QVERIFY(syncRow.count >= kCycles);
        QVERIFY2(std::abs(syncRow.rateHz - 1000.0) < 20.0, std::to_string(syncRow.rateHz).c_str());
        const int hb = m.find(1, 0x711, false);
        QVERIFY(hb >= 0);
        QVERIFY2(std::abs(m.rows()[std::size_t(hb)].rateHz - 50.0) < 3.0,
                 std::to_string(m.rows()[std::size_t(hb)].rateHz).c_str());
        QVERIFY(m.data(m.index(hb, FrameMonitorModel::Meaning))
                    .toString()
                    .contains(QStringLiteral("heartbeat slave-leg-1")));
        const int tpdo = m.find(1, 0x191, false);
        QVERIFY(tpdo >= 0);
        QVERIFY(m.data(m.index(tpdo, FrameMonitorModel::Meaning)).toString().contains(QStringLiteral(" mm")));
        QCOMPARE(m.rows()[std::size_t(tpdo)].malformed, std::uint64_t(0));

        // Buses: counters and the measured load against the prediction from the configuration.
        QCOMPARE(panel.busTable()->rowCount(), 2);
        QCOMPARE(panel.busTable()->item(0, 0)->text(), QStringLiteral("master"));
        QCOMPARE(panel.busTable()->item(1, 0)->text(), QStringLiteral("slave"));
        const can::CanConfig canConfig = can::CanConfig::fromJson(JsonReader(cfg, "").object("can"));
        const auto predicted = can::computeBusLoads(canConfig);
        for (std::size_t i = 0; i < 2; ++i) {
            const BusDiagnostics& b = snap.rig.buses[i];
            QVERIFY(b.framesIn > kCycles && b.framesOut > kCycles);
            QCOMPARE(panel.busTable()->item(int(i), 2)->text(), QString::number(b.framesIn));
            const double ratio = b.load / predicted[i].load;
            QVERIFY2(ratio > 0.85 && ratio < 1.1, (predicted[i].bus + ": measured " + std::to_string(b.load) +
                                                   " predicted " + std::to_string(predicted[i].load))
                                                      .c_str());
        }

        // Nodes and the EMCY history.
        const int leg1 = int(RigNode::SlaveLeg1);
        QCOMPARE(panel.nodeTable()->item(leg1, 1)->text(), QString::fromLatin1(toString(NmtState::Operational)));
        QVERIFY(snap.rig.emcyTotal >= 1);
        QVERIFY(panel.emcyList()->topLevelItemCount() >= 1);
        QTreeWidgetItem* first = panel.emcyList()->topLevelItem(0);
        QCOMPARE(first->text(1), QStringLiteral("needle-drive"));
        QCOMPARE(first->text(2),
                 QStringLiteral("0x%1").arg(snap.rig.emcy[0].errorCode, 4, 16, QLatin1Char('0')).toUpper());
        QVERIFY(snap.rig.emcy[0].errorCode != 0);
        panel.update(snap); // the same snapshot again adds nothing
        QCOMPARE(std::uint64_t(panel.emcyList()->topLevelItemCount()), snap.rig.emcyTotal);

        // Histogram: every cycle is in the bins.
        QCOMPARE(panel.histogram()->periodError().total(), snap.loop.cycles);

        // The trace: every line reads back, bus 0 under its interface name, and holds the run.
        const auto lines = ns::test::readTrace(tracePath.toStdString());
        const auto slaveLines = ns::test::readTrace(sim::tracePathFor(tracePath.toStdString(), "slave", 1));
        QVERIFY(lines.size() > kCycles * 5);
        QCOMPARE(lines.front().interface, std::string("vcan-master"));
        QCOMPARE(slaveLines.front().interface, std::string("vcan-slave"));
        std::size_t syncLines = 0;
        for (const auto& r : lines)
            syncLines += r.frame.id == 0x080 && r.direction == can::TraceDirection::Tx;
        QCOMPARE(syncLines, std::size_t(kCycles)); // armed after the boot: one SYNC per cycle since
        QVERIFY(syncRow.count > kCycles);          // the monitor saw the boot's too
        QVERIFY(panel.traceStatusText().contains(QString::number(lines.size() + slaveLines.size())));
        QVERIFY(panel.traceStatusText().startsWith(QStringLiteral("Trace stopped")));

        // The status panel's bus section, from the same snapshot.
        ConsoleViewState vs;
        fillViewState(snap, vs);
        QCOMPARE(vs.status.buses.size(), std::size_t(2));
        QCOMPARE(vs.status.buses[1].name, std::string("slave"));
        QCOMPARE(vs.status.buses[1].load, snap.rig.buses[1].load);
        StatusPanel status;
        status.setState(vs.status);
        QStringList labels;
        for (auto* l : status.findChildren<QLabel*>())
            labels << l->text();
        QVERIFY2(labels.contains(QStringLiteral("master bus")) && labels.contains(QStringLiteral("slave bus")),
                 qPrintable(labels.join(QStringLiteral(" | "))));
        int bars = 0;
        for (auto* b : status.findChildren<QProgressBar*>())
            if (b->value() > 0) ++bars;
        QCOMPARE(bars, 2);
    }

    void tracePathIsAbsoluteInTheSessionFolderAndShownWhole()
    {
        QTemporaryDir dir;
        const QString folder = dir.filePath(QStringLiteral("sessions/with a rather long folder name/2026"));
        QVERIFY(QDir().mkpath(folder));
        // The plain functions: a default named by the UTC time in the folder; relative paths in the folder.
        const QDateTime t(QDate(2026, 12, 16), QTime(14, 25, 1), Qt::UTC);
        QCOMPARE(defaultTracePath(QStringLiteral("/data/s"), t),
                 QStringLiteral("/data/s/needlesteer-trace-20261216T142501Z.log"));
        QCOMPARE(absoluteTracePath(QStringLiteral("a/../b.log"), QStringLiteral("/data/s")),
                 QStringLiteral("/data/s/b.log"));
        QCOMPARE(absoluteTracePath(QStringLiteral("/tmp/x.log"), QStringLiteral("/data/s")),
                 QStringLiteral("/tmp/x.log"));
        QCOMPARE(absoluteTracePath(QStringLiteral("  "), QStringLiteral("/data/s")), QString());

        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));

        sim::SimStack& stack = *stackOwner;
        NS_VERIFY_OK(stack.boot());
        DiagnosticsPanel panel;
        panel.resize(420, 500);
        panel.attach(&stack.consoleStack());
        panel.setTraceFolder(folder);
        const QString shownDefault = panel.tracePath();
        QVERIFY2(QFileInfo(shownDefault).isAbsolute(), qPrintable(shownDefault));
        QCOMPARE(QFileInfo(shownDefault).absolutePath(), QDir::cleanPath(folder));
        QVERIFY(QFileInfo(shownDefault).fileName().startsWith(QStringLiteral("needlesteer-trace-")));
        // Shown whole: the full path in the tooltip and the accessible description; elided in
        // the middle (start and file name kept) when the label is narrower than the path.
        PathLabel* label = panel.tracePathLabel();
        QCOMPARE(label->toolTip(), shownDefault);
        QCOMPARE(label->accessibleDescription(), shownDefault);
        QCOMPARE(label->path(), shownDefault);
        {
            PathLabel shown;
            shown.setPath(shownDefault);
            const int whole = shown.fontMetrics().horizontalAdvance(shownDefault);
            shown.resize(whole / 2, 30);
            shown.show();
            QVERIFY(QTest::qWaitForWindowExposed(&shown));
            QVERIFY2(shown.text().contains(QChar(0x2026)), qPrintable(shown.text()));
            QVERIFY(shown.text().startsWith(shownDefault.left(3)));
            QVERIFY(shown.text().endsWith(QStringLiteral(".log")));
            shown.resize(whole + 40, 30);
            QCOMPARE(shown.text(), shownDefault);
            QCOMPARE(shown.toolTip(), shownDefault);
        }

        // "Choose…": a relative answer lands in the session folder, not the working directory;
        // cancelling keeps the path.
        QString offered;
        panel.setFileChooser([&](const QString& current) {
            offered = current;
            return QStringLiteral("chosen.log");
        });
        panel.traceChooseButton()->click();
        QCOMPARE(offered, shownDefault);
        const QString chosen = QDir(folder).filePath(QStringLiteral("chosen.log"));
        QCOMPARE(panel.tracePath(), QDir::cleanPath(chosen));
        QCOMPARE(label->toolTip(), QDir::cleanPath(chosen));
        panel.setFileChooser([](const QString&) { return QString(); });
        panel.chooseTraceFile();
        QCOMPARE(panel.tracePath(), QDir::cleanPath(chosen));
        panel.setTraceFolder(dir.path()); // a chosen path is not reset by the folder
        QCOMPARE(panel.tracePath(), QDir::cleanPath(chosen));

        // The trace writes there, and the status names the absolute file.
        QVERIFY2(panel.startTrace(), qPrintable(panel.traceError()));
        QVERIFY2(panel.traceStatusText().contains(QDir::cleanPath(chosen)), qPrintable(panel.traceStatusText()));
        panel.stopTrace();
        QVERIFY(QFileInfo::exists(chosen));
        QVERIFY(!QFileInfo::exists(QDir::current().filePath(QStringLiteral("chosen.log"))));
        // A relative path given directly is taken in the folder too.
        QVERIFY2(panel.startTrace(QStringLiteral("direct.log")), qPrintable(panel.traceError()));
        panel.stopTrace();
        QVERIFY(QFileInfo::exists(QDir(dir.path()).filePath(QStringLiteral("direct.log"))));
    }

    void traceRefusesAFileItCannotCreate()
    {
        const auto stackOwner = ns::test::valueOf(sim::SimStack::create(config()));
        sim::SimStack& stack = *stackOwner;
        DiagnosticsPanel panel;
        QVERIFY(!panel.startTrace(QStringLiteral("x.log"))); // no stack attached
        panel.attach(&stack.consoleStack());
        QVERIFY(!panel.startTrace(QStringLiteral("/nonexistent-dir/trace.log")));
        QVERIFY2(panel.traceError().contains(QStringLiteral("/nonexistent-dir/trace.log")),
                 qPrintable(panel.traceError()));
        QVERIFY(!stack.consoleStack().traceStatus().armed);
        QVERIFY(panel.traceStatusText().startsWith(QStringLiteral("Cannot trace")));
    }
};

QTEST_MAIN(TestUiDiagnostics)
#include "tst_ui_diagnostics.moc"
