// Procedure and status panels (offscreen): they show the state they are given and emit requests.
#include "app/console/console_controller.hpp"
#include "ui/live_text.hpp"
#include "ui/procedure_panel.hpp"
#include "ui/status_panel.hpp"

#include <QApplication>
#include <QDoubleSpinBox>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTreeWidget>
#include <QWheelEvent>
#include <QtTest>
#include <limits>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

class TestUiPanels : public QObject {
    Q_OBJECT
private:
    static ProcedureViewState allEnabled()
    {
        ProcedureViewState s;
        s.enabledActions = kActionEngage | kActionClutch | kActionLockOrientation | kActionNextStep | kActionRetract |
                           kActionSetTarget;
        return s;
    }

private slots:
    void procedureHighlightsTheCurrentStep()
    {
        ProcedurePanel panel;
        QListWidget* list = panel.stepList();
        QCOMPARE(list->count(), kProcedureStepCount);
        for (int current = 0; current < kProcedureStepCount; ++current) {
            ProcedureViewState s;
            s.current = static_cast<ProcedureStep>(current);
            s.completedSteps = (1u << current) - 1; // everything before is done
            panel.setState(s);
            int highlighted = 0;
            for (int i = 0; i < list->count(); ++i) {
                QListWidgetItem* item = list->item(i);
                const bool isCurrent = i == current;
                QCOMPARE(item->font().bold(), isCurrent);
                QCOMPARE(item->data(Qt::UserRole).toBool(), isCurrent);
                QCOMPARE(item->text().startsWith(QStringLiteral("\u25B6")), isCurrent);
                QCOMPARE(item->text().startsWith(QStringLiteral("\u2713")), i < current);
                QVERIFY(item->text().contains(ProcedurePanel::stepName(static_cast<ProcedureStep>(i))));
                if (item->background().style() != Qt::NoBrush) ++highlighted;
            }
            QCOMPARE(highlighted, 1);
            QVERIFY(list->item(current)->background().style() != Qt::NoBrush);
        }
    }

    void procedureShowsInstructionAndMeasurement()
    {
        ProcedurePanel panel;
        ProcedureViewState s = allEnabled();
        s.instruction = "Push the handle to insert the needle.";
        s.measurement = "Tip 3.2 mm from the target.";
        s.insertionPass = 2;
        panel.setState(s);
        QCOMPARE(panel.instructionLabel()->text(), QStringLiteral("Push the handle to insert the needle."));
        QCOMPARE(panel.measurementLabel()->text(), QStringLiteral("Tip 3.2 mm from the target."));
        s.measurement.clear();
        panel.setState(s);
        QVERIFY(panel.measurementLabel()->isHidden());
    }

    void measurementIsALiveFigureAtMostTenTimesASecond()
    {
        // ui/live_text.hpp: each new text of the wrapped label laid the panel out again, at every
        // poll. A new figure within LiveText::kIntervalMs of the last one waits (the latest), and
        // is shown when the interval is up.
        ProcedurePanel panel;
        ProcedureViewState s = allEnabled();
        s.measurement = "Depth 10.0 mm";
        panel.setState(s);
        QCOMPARE(panel.measurementLabel()->text(), QStringLiteral("Depth 10.0 mm")); // the first at once
        QElapsedTimer clock;
        clock.start();
        s.measurement = "Depth 10.1 mm";
        panel.setState(s);
        s.measurement = "Depth 10.2 mm";
        panel.setState(s);
        if (clock.elapsed() < LiveText::kIntervalMs) // (unless this machine was slower than that)
            QCOMPARE(panel.measurementLabel()->text(), QStringLiteral("Depth 10.0 mm"));
        QTRY_COMPARE_WITH_TIMEOUT(panel.measurementLabel()->text(), QStringLiteral("Depth 10.2 mm"), 1000);

        // Polled at about 1 kHz for 0.3 s, a new figure each time: shown a handful of times.
        QLabel label;
        LiveText live(&label);
        int shown = 0;
        int i = 0;
        QString last;
        clock.restart();
        for (; clock.elapsed() < 300; ++i) {
            live.set(QString::number(i));
            QTest::qWait(1);
            if (label.text() != last) {
                ++shown;
                last = label.text();
            }
        }
        QVERIFY2(i > 50 && shown >= 2 && shown <= 5, qPrintable(QStringLiteral("%1 of %2").arg(shown).arg(i)));
        // The last figure is shown within the interval; set again, nothing waits.
        QTRY_COMPARE_WITH_TIMEOUT(label.text(), QString::number(i - 1), 1000);
        QVERIFY(!live.pending());
        // Back to the shown text before the interval is up: what waited is dropped.
        QLabel other;
        LiveText again(&other);
        again.set(QStringLiteral("a")); // the first: at once
        again.set(QStringLiteral("b"));
        QVERIFY(again.pending());
        again.set(QStringLiteral("a"));
        QVERIFY(!again.pending());
        QTest::qWait(2 * LiveText::kIntervalMs);
        QCOMPARE(other.text(), QStringLiteral("a"));
    }

    void buttonsEmitTheOppositeOfTheShownState()
    {
        ProcedurePanel panel;
        QSignalSpy engage(&panel, &ProcedurePanel::engageRequested);
        QSignalSpy clutch(&panel, &ProcedurePanel::clutchRequested);
        QSignalSpy lock(&panel, &ProcedurePanel::lockOrientationRequested);
        QSignalSpy next(&panel, &ProcedurePanel::nextStepRequested);
        QSignalSpy retract(&panel, &ProcedurePanel::retractRequested);

        ProcedureViewState s = allEnabled();
        panel.setState(s);
        QTest::mouseClick(panel.engageButton(), Qt::LeftButton);
        QTest::mouseClick(panel.clutchButton(), Qt::LeftButton);
        QTest::mouseClick(panel.lockButton(), Qt::LeftButton);
        QTest::mouseClick(panel.nextButton(), Qt::LeftButton);
        QTest::mouseClick(panel.retractButton(), Qt::LeftButton);
        QCOMPARE(engage.count(), 1);
        QCOMPARE(engage.at(0).at(0).toBool(), true);
        QCOMPARE(clutch.at(0).at(0).toBool(), true);
        QCOMPARE(lock.at(0).at(0).toBool(), true);
        QCOMPARE(next.count(), 1);
        QCOMPARE(retract.count(), 1);

        // The panel does not toggle by itself: only a new state changes what it asks for.
        QTest::mouseClick(panel.engageButton(), Qt::LeftButton);
        QCOMPARE(engage.at(1).at(0).toBool(), true);
        s.engaged = s.clutchActive = s.orientationLocked = true;
        panel.setState(s);
        QVERIFY(panel.engageButton()->text().contains(QStringLiteral("Disengage")));
        QTest::mouseClick(panel.engageButton(), Qt::LeftButton);
        QTest::mouseClick(panel.clutchButton(), Qt::LeftButton);
        QTest::mouseClick(panel.lockButton(), Qt::LeftButton);
        QCOMPARE(engage.at(2).at(0).toBool(), false);
        QCOMPARE(clutch.at(1).at(0).toBool(), false);
        QCOMPARE(lock.at(1).at(0).toBool(), false);
    }

    void disabledActionsDoNotEmit()
    {
        ProcedurePanel panel;
        QSignalSpy engage(&panel, &ProcedurePanel::engageRequested);
        QSignalSpy next(&panel, &ProcedurePanel::nextStepRequested);
        QSignalSpy target(&panel, &ProcedurePanel::setTargetRequested);
        ProcedureViewState s;
        s.enabledActions = kActionNextStep;
        panel.setState(s);
        QVERIFY(!panel.engageButton()->isEnabled());
        QVERIFY(!panel.setTargetButton()->isEnabled());
        QVERIFY(panel.nextButton()->isEnabled());
        QVERIFY(!panel.triggerEngage());
        QVERIFY(!panel.triggerRetract());
        QVERIFY(panel.triggerNextStep());
        QTest::mouseClick(panel.engageButton(), Qt::LeftButton);
        QCOMPARE(engage.count(), 0);
        QCOMPARE(next.count(), 1);
        QCOMPARE(target.count(), 0);
    }

    void setTargetEmitsMetres()
    {
        ProcedurePanel panel;
        QSignalSpy target(&panel, &ProcedurePanel::setTargetRequested);
        ProcedureViewState s = allEnabled();
        s.target = Vec3(0.002, -0.003, -0.041);
        panel.setState(s);
        auto editors = panel.targetEditors();
        QCOMPARE(editors[0]->value(), 2.0);
        QCOMPARE(editors[2]->value(), -41.0);
        editors[0]->setValue(5.5);
        editors[1]->setValue(-1.0);
        editors[2]->setValue(-38.5);
        QTest::mouseClick(panel.setTargetButton(), Qt::LeftButton);
        QCOMPARE(target.count(), 1);
        QCOMPARE(target.at(0).at(0).toDouble(), 0.0055);
        QCOMPARE(target.at(0).at(1).toDouble(), -0.001);
        QCOMPARE(target.at(0).at(2).toDouble(), -0.0385);
    }

    void statusShowsEachFaultWithItsReasonAndRemedy()
    {
        StatusPanel panel;
        StatusViewState s;
        s.state = SupervisorState::Fault;
        s.stateReason = "heartbeat of slave-leg-2 lost for 62 ms";
        s.rearmAllowed = true;
        s.rearmHint = "Clear the faults, then press Re-arm.";
        s.faults = {
            {"heartbeat lost", "slave-leg-2: no heartbeat for 62 ms (timeout 60 ms)",
             "Check the slave bus cable and the drive's power, then re-arm.", 12.5, true, true},
            {"encoder inconsistency", "master chains disagree by 0.8 deg (limit 0.5 deg)",
             "Hold the master still; if it persists, recalibrate the encoders.", 13.25, false, true},
            {"force overload", "needle force 9.1 N above the 8.0 N limit", "Retract the needle slightly, then re-arm.",
             14.0, false, false},
        };
        panel.setState(s);
        const QString text = panel.visibleText();
        for (const FaultView& f : s.faults) {
            QVERIFY2(text.contains(QString::fromStdString(f.name)), qPrintable(text));
            QVERIFY2(text.contains(QString::fromStdString(f.reason)), qPrintable(text));
            QVERIFY2(text.contains(QString::fromStdString(f.remedy)), qPrintable(text));
        }
        QCOMPARE(panel.faultList()->topLevelItemCount(), 3);
        QCOMPARE(panel.faultList()->topLevelItem(1)->text(0), QStringLiteral("13.250"));
        QVERIFY(text.contains(QStringLiteral("Clear the faults, then press Re-arm.")));
        QVERIFY(panel.reasonLabel()->text().contains(QStringLiteral("heartbeat of slave-leg-2 lost")));
        QVERIFY(panel.stateLabel()->text().contains(StatusPanel::stateName(SupervisorState::Fault)));
        QVERIFY(panel.rearmButton()->isEnabled());
        // active faults are bold, cleared ones are not
        QVERIFY(panel.faultList()->topLevelItem(0)->font(1).bold());
        QVERIFY(!panel.faultList()->topLevelItem(1)->font(1).bold());
        // The same faults again (display rate): the rows are kept, not rebuilt.
        QTreeWidgetItem* first = panel.faultList()->topLevelItem(0);
        s.stateReason = "still waiting";
        panel.setState(s);
        QCOMPARE(panel.faultList()->topLevelItem(0), first);
        s.faults[1].active = true;
        panel.setState(s);
        QVERIFY(panel.faultList()->topLevelItem(1)->font(1).bold());

        s.faults.clear();
        s.rearmAllowed = false;
        panel.setState(s);
        QCOMPARE(panel.faultList()->topLevelItemCount(), 1);
        QVERIFY(panel.faultList()->topLevelItem(0)->text(1).contains(QStringLiteral("No faults")));
        QVERIFY(!panel.rearmButton()->isEnabled());
    }

    void statusShowsStateModeLoopAndBuses()
    {
        StatusPanel panel;
        StatusViewState s;
        s.backend = "simulated rig";
        s.state = SupervisorState::Steer;
        s.loop.rateHz = 999.7;
        s.loop.periodErrorMedian = 62e-6;
        s.loop.periodErrorP99 = 0.41e-3;
        s.loop.periodErrorMax = 2.3e-3;
        s.loop.timerBaselineP99 = 0.38e-3;
        s.loop.deadlineMisses = 3;
        s.buses = {{"master", 0.215, false, 0}, {"slave", 0.5, true, 7}};
        panel.setState(s);
        QVERIFY(panel.modeLabel()->text().contains(QStringLiteral("steer")));
        const QString loop = panel.loopLabel()->text();
        QVERIFY2(loop.contains(QStringLiteral("999.7 Hz")), qPrintable(loop));
        QVERIFY2(loop.contains(QStringLiteral("0.062 ms")), qPrintable(loop));
        QVERIFY2(loop.contains(QStringLiteral("0.410 ms")), qPrintable(loop));
        QVERIFY2(loop.contains(QStringLiteral("0.380 ms")), qPrintable(loop));
        QVERIFY2(loop.contains(QStringLiteral("deadline misses 3")), qPrintable(loop));
        const QString text = panel.visibleText();
        QVERIFY2(text.contains(QStringLiteral("21.5 % load")), qPrintable(text));
        QVERIFY2(text.contains(QStringLiteral("slave: BUS OFF")), qPrintable(text));
        QVERIFY2(text.contains(QStringLiteral("7 error frames")), qPrintable(text));
        QVERIFY(text.contains(QStringLiteral("simulated rig")));
        // fewer buses later: the extra row is hidden, not shown stale
        s.buses.resize(1);
        panel.setState(s);
        QVERIFY(!panel.visibleText().contains(QStringLiteral("BUS OFF")));
    }

    void nodeTableMarksUnhealthyNodes()
    {
        StatusPanel panel;
        StatusViewState s;
        for (auto& n : s.nodes) {
            n.nmt = NmtState::Operational;
            n.drive = DriveState::OperationEnabled;
            n.heartbeatOk = true;
            n.heartbeatAge = 0.005;
        }
        const int leg = static_cast<int>(RigNode::SlaveLeg2);
        s.nodes[leg].heartbeatOk = false;
        s.nodes[leg].heartbeatAge = 0.062;
        s.nodes[leg].lastEmcyCode = 0x8130;
        s.nodes[leg].emcyCount = 2;
        panel.setState(s);
        QTableWidget* t = panel.nodeTable();
        QCOMPARE(t->rowCount(), static_cast<int>(kRigNodeCount));
        QCOMPARE(t->item(leg, 0)->text(), QStringLiteral("slave-leg-2"));
        QVERIFY(t->item(leg, 3)->text().contains(QStringLiteral("LOST (62 ms)")));
        QCOMPARE(t->item(leg, 5)->text(), QStringLiteral("0x8130 (2)"));
        QVERIFY(t->item(leg, 0)->background().style() != Qt::NoBrush);
        QVERIFY(t->item(0, 0)->background().style() == Qt::NoBrush);
        QVERIFY(t->item(0, 3)->text().contains(QStringLiteral("ok")));
        QCOMPARE(t->item(0, 1)->text(), QStringLiteral("operational"));
    }

    void liveFiguresAtAQuarterSecond()
    {
        // Ages and bus loads change every poll: shown every StatusPanel::kAgeIntervalMs, a
        // changed flag (heartbeat lost, bus off) at once.
        StatusPanel panel;
        StatusViewState s;
        for (auto& n : s.nodes) {
            n.heartbeatOk = true;
            n.heartbeatAge = 0.005;
        }
        s.buses = {{"master", 0.215, false, 0}};
        QElapsedTimer clock;
        clock.start();
        panel.setState(s);
        QTableWidget* t = panel.nodeTable();
        QVERIFY(t->item(0, 3)->text().contains(QStringLiteral("ok (5 ms)")));
        s.nodes[0].heartbeatAge = 0.017;
        s.buses[0].load = 0.301;
        panel.setState(s);
        if (clock.elapsed() < StatusPanel::kAgeIntervalMs / 2) {
            QVERIFY(t->item(0, 3)->text().contains(QStringLiteral("ok (5 ms)"))); // held
            QVERIFY(panel.visibleText().contains(QStringLiteral("21.5 % load")));
        }
        s.nodes[1].heartbeatOk = false; // a flag: at once
        s.nodes[1].heartbeatAge = 0.070;
        s.buses[0].busOff = true;
        panel.setState(s);
        QVERIFY(t->item(1, 3)->text().contains(QStringLiteral("LOST (70 ms)")));
        QVERIFY(panel.visibleText().contains(QStringLiteral("master: BUS OFF")));
        QTest::qWait(StatusPanel::kAgeIntervalMs + 20);
        panel.setState(s);
        QVERIFY(t->item(0, 3)->text().contains(QStringLiteral("ok (17 ms)")));
        QVERIFY(panel.visibleText().contains(QStringLiteral("30.1 % load")));
    }

    void loopLineAtAQuarterSecondAMissAtOnce()
    {
        // The loop's figures change every poll: the line follows with the live figures; a new
        // deadline miss is shown at once.
        StatusPanel panel;
        StatusViewState s;
        s.loop.rateHz = 1000;
        s.loop.periodErrorP99 = 0.050e-3;
        QTest::qWait(StatusPanel::kAgeIntervalMs + 20); // past the constructor's empty state
        QElapsedTimer clock;
        clock.start();
        panel.setState(s);
        QVERIFY2(panel.loopLabel()->text().contains(QStringLiteral("p99 0.050 ms")),
                 qPrintable(panel.loopLabel()->text()));
        s.loop.periodErrorP99 = 0.070e-3;
        panel.setState(s);
        if (clock.elapsed() < StatusPanel::kAgeIntervalMs / 2)
            QVERIFY2(panel.loopLabel()->text().contains(QStringLiteral("p99 0.050 ms")), // held
                     qPrintable(panel.loopLabel()->text()));
        s.loop.deadlineMisses = 1;
        panel.setState(s);
        QVERIFY2(panel.loopLabel()->text().contains(QStringLiteral("deadline misses 1")),
                 qPrintable(panel.loopLabel()->text()));
        QVERIFY(panel.loopLabel()->text().contains(QStringLiteral("p99 0.070 ms")));
        s.loop.periodErrorP99 = 0.090e-3;
        QTest::qWait(StatusPanel::kAgeIntervalMs + 20);
        panel.setState(s);
        QVERIFY(panel.loopLabel()->text().contains(QStringLiteral("p99 0.090 ms")));
    }

    void emergencyStopAndRearmEmit()
    {
        StatusPanel panel;
        QSignalSpy estop(&panel, &StatusPanel::emergencyStopRequested);
        QSignalSpy rearm(&panel, &StatusPanel::rearmRequested);
        QTest::mouseClick(panel.emergencyStopButton(), Qt::LeftButton);
        QCOMPARE(estop.count(), 1);
        QTest::mouseClick(panel.rearmButton(), Qt::LeftButton); // disabled by default
        QCOMPARE(rearm.count(), 0);
        StatusViewState s;
        s.rearmAllowed = true;
        panel.setState(s);
        QTest::mouseClick(panel.rearmButton(), Qt::LeftButton);
        QCOMPARE(rearm.count(), 1);
        // the emergency stop is never disabled, whatever the state
        s.state = SupervisorState::EmergencyStop;
        s.emergencyStopActive = true;
        panel.setState(s);
        QVERIFY(panel.emergencyStopButton()->isEnabled());
        QVERIFY(panel.stateLabel()->text().contains(QStringLiteral("EMERGENCY STOP")));
    }
    void actionMaskComesFromTheSupervisorsTable()
    {
        // Every state x step x needle in/out: the buttons offered are the table's transitions.
        using S = SafetyState;
        for (int si = 0; si < static_cast<int>(S::Count); ++si) {
            for (int step = 0; step < kProcedureStepCount; ++step) {
                for (bool retracted : {true, false}) {
                    OperatorState snap;
                    snap.state = static_cast<S>(si);
                    snap.step = static_cast<ProcedureStep>(step);
                    snap.transitionFacts.needleRetracted = retracted;
                    const std::uint32_t a = operatorActions(snap);
                    const S s = snap.state;
                    const TransitionFacts& f = snap.transitionFacts;
                    const QString where = QString("%1 / %2 / %3").arg(toString(s), toString(snap.step)).arg(retracted);
                    const bool stopped = s == S::Fault || s == S::EmergencyStop;
                    if (stopped) {
                        QVERIFY2((a & ~(kActionReleaseStop | kActionRearm)) == 0, qPrintable(where));
                        continue;
                    }
                    QVERIFY2(bool(a & kActionEngage) ==
                                 isAllowed(s, isEngaged(s) ? SafetyTrigger::Disengage : SafetyTrigger::Engage, f),
                             qPrintable(where));
                    QVERIFY2(bool(a & kActionClutch) == isEngaged(s), qPrintable(where));
                    if (a & kActionLockOrientation)
                        QVERIFY2(
                            isAllowed(s, s == S::Insert ? SafetyTrigger::SelectSteer : SafetyTrigger::SelectInsert, f),
                            qPrintable(where));
                    if (a & kActionRetract) QVERIFY2(isAllowed(s, SafetyTrigger::SelectRetract, f), qPrintable(where));
                    QVERIFY(!(a & (kActionReleaseStop | kActionRearm)));
                }
            }
        }
        // The blocking defect: aligned (step Insert) with the robot still in Align, Lock orientation
        // is the way into Insert and must be offered.
        OperatorState snap;
        snap.state = S::Align;
        snap.step = ProcedureStep::Insert;
        QVERIFY(operatorActions(snap) & kActionLockOrientation);
        snap.step = ProcedureStep::Align; // not aligned yet: not offered
        QVERIFY(!(operatorActions(snap) & kActionLockOrientation));
        snap.state = S::Insert;
        snap.step = ProcedureStep::Check; // locked: unlock to steer
        QVERIFY(operatorActions(snap) & kActionLockOrientation);
    }

    void vesselClearanceWarningAndNeedleHoldAreShown()
    {
        // The loop's breach monitor and the supervisor's needle hold, from the snapshot to the Now panel.
        ControlSnapshot raw;
        raw.state = SafetyState::Insert;
        raw.step = ProcedureStep::Insert;
        raw.sample.needleDepth = 0.008;
        raw.breachWarning = 0.003;
        raw.breachHold = 0.0015;
        ConsoleViewState view;
        fillViewState(raw, view); // no structure: NaN, nothing shown
        QVERIFY(view.procedure.clearance.empty());
        QVERIFY(view.procedure.clearanceAlert.empty());
        raw.breachDistance = 0.0025;
        raw.breachLevel = planning::BreachLevel::Warning;
        fillViewState(raw, view);
        QCOMPARE(view.procedure.clearance, std::string("Distance to vessel: 2.5 mm"));
        QCOMPARE(view.procedure.clearanceAlert,
                 std::string("Warning: the needle is 2.5 mm from the vessel (warning at 3.0 mm, hold at 1.5 mm)."));
        ProcedurePanel panel;
        panel.setState(view.procedure);
        QCOMPARE(panel.clearanceLabel()->accessibleName(), QStringLiteral("Vessel clearance"));
        QCOMPARE(panel.clearanceLabel()->text(), QStringLiteral("Distance to vessel: 2.5 mm"));
        QVERIFY(!panel.clearanceAlertLabel()->isHidden());
        // The hold, the shaft still within: no re-arm, the way out told.
        raw.breachDistance = 0.0014;
        raw.breachLevel = planning::BreachLevel::Hold;
        raw.needleHold.latched = true;
        raw.needleHold.causePresent = true;
        raw.needleHold.distance = 0.0015;
        raw.needleHold.threshold = 0.0015;
        fillViewState(raw, view);
        QCOMPARE(view.procedure.clearanceAlert,
                 std::string("Needle hold: the needle came within 1.5 mm of the vessel (hold at 1.5 mm) and goes no "
                             "deeper. Pull the handle back to take it out; then Re-arm."));
        QVERIFY(!(view.procedure.enabledActions & kActionRearm));
        QVERIFY(!(view.procedure.enabledActions & kActionLockOrientation)); // no unlocking to steer while held
        // Clear again: re-arm offered where the operator is (the Now panel and the status panel).
        raw.breachDistance = 0.004;
        raw.needleHold.causePresent = false;
        fillViewState(raw, view);
        QVERIFY(view.procedure.clearanceAlert.find("It is clear again: Re-arm") != std::string::npos);
        QVERIFY(view.procedure.enabledActions & kActionRearm);
        QVERIFY(view.status.rearmAllowed);
        panel.setState(view.procedure);
        QVERIFY(panel.rearmButton()->isEnabled());
        QVERIFY(!panel.rearmButton()->isHidden());
        QCOMPARE(faultRemedyText(FaultKind::NeedleHold),
                 std::string("pull the handle back to take the needle away from the critical structure, then re-arm"));
    }

    void statusPanelShowsTheDistanceToTheVessel()
    {
        // The Now panel's "Distance to vessel" repeated in the Status panel's Rig group.
        ControlSnapshot raw;
        raw.state = SafetyState::Insert;
        raw.step = ProcedureStep::Insert;
        raw.breachWarning = 0.003;
        raw.breachHold = 0.0015;
        ConsoleViewState view;
        fillViewState(raw, view); // no structure: hidden
        StatusPanel status;
        status.show();
        status.setState(view.status);
        QVERIFY(view.status.clearance.empty());
        QVERIFY(status.clearanceLabel()->isHidden());
        QVERIFY(!status.visibleText().contains(QStringLiteral("vessel")));
        raw.breachDistance = 0.0074;
        fillViewState(raw, view);
        status.setState(view.status);
        QCOMPARE(status.clearanceLabel()->accessibleName(), QStringLiteral("Status vessel clearance"));
        QCOMPARE(status.clearanceLabel()->text(), QStringLiteral("Distance to vessel: 7.4 mm"));
        QCOMPARE(view.status.clearance, view.procedure.clearance);
        QVERIFY(!status.clearanceLabel()->isHidden());
        QVERIFY(!view.status.clearanceAlert);
        QVERIFY(status.clearanceLabel()->styleSheet().isEmpty());
        QVERIFY(status.visibleText().contains(QStringLiteral("Distance to vessel: 7.4 mm")));
        // Warned: amber.
        raw.breachDistance = 0.0021;
        raw.breachLevel = planning::BreachLevel::Warning;
        fillViewState(raw, view);
        status.setState(view.status);
        QCOMPARE(status.clearanceLabel()->text(), QStringLiteral("Distance to vessel: 2.1 mm"));
        QVERIFY(view.status.clearanceAlert);
        QVERIFY(status.clearanceLabel()->styleSheet().contains(QStringLiteral("#b05a00")));
        // The structure cleared: hidden again.
        raw.breachDistance = std::numeric_limits<double>::quiet_NaN();
        raw.breachLevel = planning::BreachLevel::Clear;
        fillViewState(raw, view);
        status.setState(view.status);
        QVERIFY(status.clearanceLabel()->isHidden());
    }
    void emergencyStopIsReleasedThenRearmed()
    {
        OperatorState snap;
        snap.state = SafetyState::EmergencyStop;
        snap.sample.needleDepth = 0.0102;
        snap.transitionFacts.needleRetracted = false;
        snap.emergencyStopPressed = true;
        snap.faultCount = 1;
        snap.faults[0].kind = FaultKind::EmergencyStop;
        snap.faults[0].causePresent = true;
        // Pressed: release offered, re-arm not; the way back is told.
        QCOMPARE(operatorActions(snap), std::uint32_t(kActionReleaseStop));
        const std::string stopText = operatorInstruction(snap);
        QVERIFY2(stopText == "Emergency stop: the needle is held at 10.2 mm. 1. Make the workspace safe. 2. Release "
                             "emergency stop. 3. Re-arm.",
                 stopText.c_str());
        QVERIFY(stopText.find("Push the handle") == std::string::npos);
        ConsoleViewState view;
        fillViewState(snap, view);
        QVERIFY(view.status.releaseAllowed);
        QVERIFY(!view.status.rearmAllowed);
        QVERIFY(view.procedure.stopped);
        // Released: re-arm offered.
        snap.emergencyStopPressed = false;
        snap.faults[0].causePresent = false;
        QCOMPARE(operatorActions(snap), std::uint32_t(kActionRearm));
        QVERIFY(operatorInstruction(snap).find("Stop released: re-arm") == 0);
        fillViewState(snap, view);
        QVERIFY(!view.status.releaseAllowed);
        QVERIFY(view.status.rearmAllowed);
        // Another cause still present: no re-arm, and it says which.
        snap.faultCount = 2;
        snap.faults[1].kind = FaultKind::ForceLimit;
        snap.faults[1].causePresent = true;
        QCOMPARE(operatorActions(snap), std::uint32_t(0));
        QVERIFY(operatorInstruction(snap).find("force-limit is still present") != std::string::npos);
        // Re-armed with the needle in: engaging is the way on (the table engages to Insert).
        snap = OperatorState{};
        snap.state = SafetyState::Ready;
        snap.step = ProcedureStep::Insert;
        snap.sample.needleDepth = 0.0102;
        snap.transitionFacts.needleRetracted = false;
        QVERIFY(operatorActions(snap) & kActionEngage);
        QVERIFY(operatorInstruction(snap).find("Ready with the needle 10.2 mm in") == 0);
    }

    void panelsOfferTheWayBackFromAStop()
    {
        // The real buttons: clicked, they emit; disabled, they do not.
        ProcedurePanel panel;
        panel.show();
        QSignalSpy release(&panel, &ProcedurePanel::releaseStopRequested);
        QSignalSpy rearm(&panel, &ProcedurePanel::rearmRequested);
        ProcedureViewState s;
        s.stopped = true;
        s.enabledActions = kActionReleaseStop;
        panel.setState(s);
        QVERIFY(panel.releaseStopButton()->isVisible());
        QCOMPARE(panel.releaseStopButton()->accessibleName(), QStringLiteral("Release emergency stop"));
        QTest::mouseClick(panel.rearmButton(), Qt::LeftButton);
        QTest::mouseClick(panel.releaseStopButton(), Qt::LeftButton);
        QCOMPARE(release.count(), 1);
        QCOMPARE(rearm.count(), 0);
        s.enabledActions = kActionRearm;
        panel.setState(s);
        QTest::mouseClick(panel.rearmButton(), Qt::LeftButton);
        QCOMPARE(rearm.count(), 1);
        s.stopped = false;
        panel.setState(s);
        QVERIFY(!panel.releaseStopButton()->isVisible());

        StatusPanel status;
        QSignalSpy statusRelease(&status, &StatusPanel::releaseStopRequested);
        StatusViewState st;
        st.releaseAllowed = true;
        status.setState(st);
        QTest::mouseClick(status.releaseStopButton(), Qt::LeftButton);
        QCOMPARE(statusRelease.count(), 1);
        QCOMPARE(status.stateLabel()->accessibleName(), QStringLiteral("Robot state"));
        QCOMPARE(status.rearmButton()->accessibleName(), QStringLiteral("Re-arm"));
    }

    void refusalsSayWhyAndWhatToDo()
    {
        OperatorState snap;
        snap.step = ProcedureStep::SetTargetAndEntry;
        snap.target = {0.060, 0.0, -0.040};
        snap.targetSet = true;
        const auto event = [](SessionEventKind kind, ProcedureStep from, ProcedureStep to, const char* text,
                              double v = 0) {
            SessionEvent e;
            e.kind = kind;
            e.from = static_cast<std::uint8_t>(from);
            e.to = static_cast<std::uint8_t>(to);
            e.value = {v, 0};
            e.setReason(text);
            return e;
        };
        using K = SessionEventKind;
        using P = ProcedureStep;
        // The texts as ControlCycle writes them ("<trigger> refused in step <step>: <refusal>").
        std::string n = noticeFor(event(K::ProcedureStep, P::SetTargetAndEntry, P::SetTargetAndEntry,
                                        "plan-confirmed refused in step set-target-and-entry: target unreachable "
                                        "through the entry point"),
                                  snap);
        QVERIFY2(n.find("Refused: the target (60.0, 0.0, -40.0) mm is out of reach: tilt 56.3 deg > limit 25 deg") == 0,
                 n.c_str());
        QVERIFY2(n.find("Choose a target within 25 deg") != std::string::npos, n.c_str());
        snap.step = P::Align;
        snap.measurements.alignmentError = 1.41 * 3.14159265358979323846 / 180;
        n = noticeFor(event(K::ProcedureStep, P::Align, P::Align,
                            "alignment-reached refused in step align: the needle does not point at the target"),
                      snap);
        QVERIFY2(n.find("alignment error 1.41 deg > tolerance 1.00 deg") != std::string::npos, n.c_str());
        snap.step = P::Done;
        n = noticeFor(event(K::OperatorAction, P::SetTargetAndEntry, P::SetTargetAndEntry,
                            "target refused at (1.0, 2.0, -40.0) mm"),
                      snap);
        QVERIFY2(n.find("Next step (N) to start a new plan") != std::string::npos, n.c_str());
        QVERIFY(n == noticeFor(event(K::ProcedureStep, P::Done, P::Done,
                                     "plan-confirmed refused in step done: not allowed in this step"),
                               snap));
        n = noticeFor(event(K::ProcedureStep, P::Insert, P::Retract, "step insert -> retract: target-reached", 0.0004),
                      snap);
        QCOMPARE(QString::fromStdString(n), QStringLiteral("Target reached: tip 0.4 mm from the target (acceptance "
                                                           "radius 1.0 mm). Press Retract (R) and pull the handle "
                                                           "back."));
        // Every OperatorAction refusal the loop reports is shown with its reason.
        n = noticeFor(event(K::OperatorAction, P::Align, P::Align,
                            "select-insert refused in ready: not allowed in this "
                            "state"),
                      snap);
        QVERIFY2(n == "Refused: select-insert refused in ready: not allowed in this state.", n.c_str());
        QVERIFY(
            noticeFor(event(K::OperatorAction, P::Align, P::Align, "clutch pressed: slave holds, master free"), snap)
                .empty());
        QVERIFY(toleranceText(ProcedureConfig{}) == "Alignment tolerance 1.0 deg; target acceptance radius 1.0 mm");
    }

    void faultReasonsSayWhatWasMeasured()
    {
        ActiveFault f;
        f.kind = FaultKind::ForceLimit;
        f.value = 8.6;
        f.threshold = 8;
        f.causePresent = true;
        f.occurrences = 6367;
        QCOMPARE(QString::fromStdString(faultReason(f)),
                 QStringLiteral("needle force 8.60 N > limit 8.00 N (still present)"));
        f.kind = FaultKind::EmergencyStop;
        f.value = f.threshold = 0;
        QCOMPARE(QString::fromStdString(faultReason(f)), QStringLiteral("the stop is latched: release it"));
        f.kind = FaultKind::RigIo; // the rig's read or write failed: which, and what to check
        f.value = kRigWriteFailed;
        QCOMPARE(QString::fromStdString(faultReason(f)),
                 QStringLiteral("the rig failed writing its CAN frames (still present)"));
        f.value = kRigReadFailed | kRigWriteFailed;
        QVERIFY(faultReason(f).find("reading and writing") != std::string::npos);
        QVERIFY(faultRemedyText(FaultKind::RigIo).find("CAN interfaces") != std::string::npos);
        f.kind = FaultKind::LoopWatchdog; // the faults table showed an empty Reason for it
        f.value = 0.1007;
        f.threshold = 0.030;
        QCOMPARE(QString::fromStdString(faultReason(f)),
                 QStringLiteral("one cycle came 100.7 ms late (watchdog 30.0 ms) (still present)"));
        for (int k = 1; k < static_cast<int>(FaultKind::Count); ++k) {
            f.kind = static_cast<FaultKind>(k);
            const std::string r = faultReason(f);
            QVERIFY2(!r.empty(), toString(f.kind)); // every kind says what was measured
            QVERIFY2(r.find("value 0") == std::string::npos && r.find("threshold") == std::string::npos, r.c_str());
            QVERIFY2(r.find("seen in") == std::string::npos, r.c_str());
        }
    }

    void stepsAreDoneOnlyWhenTheirEndingConditionWasMet()
    {
        const ProcedureConfig c;
        QVERIFY(!stepCompletedBy(ProcedureStep::Insert, ProcedureTrigger::Pause, 0.0, c));
        QVERIFY(stepCompletedBy(ProcedureStep::Insert, ProcedureTrigger::Pause, 0.012, c));
        QVERIFY(!stepCompletedBy(ProcedureStep::Insert, ProcedureTrigger::StartRetract, 0.012, c));
        QVERIFY(stepCompletedBy(ProcedureStep::Insert, ProcedureTrigger::TargetReached, 0.04, c));
        QVERIFY(!stepCompletedBy(ProcedureStep::Align, ProcedureTrigger::StartRetract, 0.0, c));
        QVERIFY(stepCompletedBy(ProcedureStep::Align, ProcedureTrigger::AlignmentReached, 0.0, c));
        QVERIFY(stepCompletedBy(ProcedureStep::Retract, ProcedureTrigger::Retracted, 0.0, c));
    }

    void quittingAsksWithTheNeedleInOrEngaged()
    {
        OperatorState snap;
        snap.state = SafetyState::Ready;
        QVERIFY(quitWarning(snap).empty());
        snap.state = SafetyState::Align;
        QVERIFY(quitWarning(snap).find("engaged (align)") != std::string::npos);
        snap.state = SafetyState::EmergencyStop;
        snap.sample.needleDepth = 0.0195;
        snap.transitionFacts.needleRetracted = false;
        const std::string w = quitWarning(snap);
        QVERIFY2(w.find("The needle is 19.5 mm in.") == 0, w.c_str());
        QVERIFY(w.find("NOT retracted") != std::string::npos);
    }

    void targetBoxesIgnoreTheWheelUnlessFocused()
    {
        ProcedurePanel panel;
        panel.resize(320, 700);
        panel.show();
        QVERIFY(QTest::qWaitForWindowExposed(&panel));
        ProcedureViewState s = allEnabled();
        panel.setState(s);
        QDoubleSpinBox* x = panel.targetEditors()[0];
        const double before = x->value();
        const auto wheel = [x] {
            const QPoint at = x->rect().center();
            QWheelEvent e(at, x->mapToGlobal(at), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier,
                          Qt::NoScrollPhase, false);
            QApplication::sendEvent(x, &e);
        };
        wheel();
        QCOMPARE(x->value(), before); // unfocused: the plan does not change
        QVERIFY(!x->hasFocus());
        x->setFocus();
        QTRY_VERIFY(x->hasFocus());
        wheel();
        QCOMPARE(x->value(), before + x->singleStep());
    }

    void typedTargetIsKeptUntilTheCoreChangesIt()
    {
        ProcedurePanel panel;
        ProcedureViewState s = allEnabled();
        s.target = Vec3(0.001, 0.002, -0.040);
        panel.setState(s);
        QCOMPARE(panel.targetEditors()[0]->value(), 1.0);
        panel.targetEditors()[0]->setValue(60.0); // typed, focus gone, refused by the core
        panel.setState(s);
        panel.setState(s);
        QCOMPARE(panel.targetEditors()[0]->value(), 60.0);
        s.target = Vec3(0.005, 0.0, -0.040); // a new target set: shown
        panel.setState(s);
        QCOMPARE(panel.targetEditors()[0]->value(), 5.0);
    }

    void contractNamesOfThePanels()
    {
        ProcedurePanel panel;
        ProcedureViewState s = allEnabled();
        s.engaged = true;
        s.orientationLocked = true;
        s.clutchActive = true;
        panel.setState(s);
        QCOMPARE(panel.engageButton()->accessibleName(), QStringLiteral("Disengage"));
        QCOMPARE(panel.clutchButton()->accessibleName(), QStringLiteral("Release clutch"));
        QCOMPARE(panel.lockButton()->accessibleName(), QStringLiteral("Unlock orientation"));
        QCOMPARE(panel.nextButton()->accessibleName(), QStringLiteral("Next step"));
        QCOMPARE(panel.retractButton()->accessibleName(), QStringLiteral("Retract"));
        QCOMPARE(panel.setTargetButton()->accessibleName(), QStringLiteral("Set target"));
        QCOMPARE(panel.instructionLabel()->accessibleName(), QStringLiteral("Instruction"));
        QCOMPARE(panel.measurementLabel()->accessibleName(), QStringLiteral("Measurement"));
        QCOMPARE(panel.noticeLabel()->accessibleName(), QStringLiteral("Notice"));
        QCOMPARE(panel.stepList()->accessibleName(), QStringLiteral("Procedure steps"));
        s.engaged = s.orientationLocked = s.clutchActive = false;
        panel.setState(s);
        QCOMPARE(panel.engageButton()->accessibleName(), QStringLiteral("Engage"));
        QCOMPARE(panel.lockButton()->accessibleName(), QStringLiteral("Lock orientation"));
    }
};

QTEST_MAIN(TestUiPanels)
#include "tst_ui_panels.moc"
