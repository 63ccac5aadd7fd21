// Procedure and status panels (offscreen): they show the state they are given and emit requests.
#include "ui/procedure_panel.hpp"
#include "ui/status_panel.hpp"

#include <QDoubleSpinBox>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTreeWidget>
#include <QtTest>

using namespace ns;
using namespace ns::ui;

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
};

QTEST_MAIN(TestUiPanels)
#include "tst_ui_panels.moc"
