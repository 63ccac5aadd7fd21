// The engineer role and the calibration panel without GL (offscreen): the PIN check (hash
// vector, wrong PIN, salt, three attempts, no engineer entry), the PIN dialog, the staged edits
// validated with the loaders' checks (field and reason, nothing saved or logged), review /
// confirm / save (file, .bak, audit lines), cancel, the zeroing math, and the zeroing on the
// simulated rig with a mis-calibrated encoder offset.
#include "app/console/calibration_model.hpp"
#include "app/window/calibration_panel.hpp"
#include "core/config/config_file.hpp"
#include "core/kinematics/master_kinematics.hpp"
#include "core/kinematics/rotations.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/engineer_pin.hpp"

#include <QApplication>
#include <QCheckBox>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QPushButton>
#include <QSignalSpy>
#include <QTableWidget>
#include <QTemporaryDir>
#include <QTimer>
#include <QtTest>
#include <fstream>
#include <random>
#include <sstream>

using namespace ns;
using namespace ns::ui;
using namespace ns::app;

namespace {

Json defaultConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default-rig.json").value();
}

/// A copy of the shipped configuration in `dir`; returns its path.
std::string copyConfig(const QTemporaryDir& dir, const Json* config = nullptr)
{
    const std::string path = dir.filePath("rig.json").toStdString();
    const std::string text = config ? config->dump(2) : test::readFile(test::resourcePath("config/default-rig.json"));
    std::ofstream(path) << text;
    return path;
}

bool exists(const std::string& path)
{
    return QFile::exists(QString::fromStdString(path));
}

/// The four joint angles the console measures when the master is at home on a rig whose true
/// geometry is `truth` and whose configuration says `config` (same directions).
std::array<double, 4> measuredAtHome(const MasterGeometry& truth, const MasterGeometry& config)
{
    const MasterInverseResult ik = solveMasterInverse(truth, Vec3::Zero());
    std::array<double, 4> phi{};
    for (int m = 0; m < 4; ++m)
        phi[static_cast<std::size_t>(m)] = config.jointFromEncoder(m, truth.encoderFromJoint(m, ik.phi[m]));
    return phi;
}

double residualOf(const MasterGeometry& g, const std::array<double, 4>& phi)
{
    MasterFkState state;
    return solveMasterForward(g, Vec4(phi[0], phi[1], phi[2], phi[3]), state).residual;
}

/// Runs the stack in simulated time with the master held at home; the snapshot at the end.
ControlSnapshot runAtHome(const Json& consoleConfig, const Json& rigConfig, double seconds)
{
    sim::SimStackOptions so;
    so.rigConfig = rigConfig;
    so.realTimeScheduling = false;
    const auto stackOwner = ns::test::valueOf(sim::SimStack::create(consoleConfig, so));
    sim::SimStack& stack = *stackOwner;
    if (const Status booted = stack.boot(); !booted.ok()) throw std::runtime_error(booted.error().message());
    stack.simRig().virtualOperator().setTargetPose(Vec3::Zero(), stack.simRig().groundTruth().handlePosition);
    stack.setWorldHook([&](double t) {
        if (t > seconds) stack.loop().requestStop();
    });
    stack.start();
    // The world hook stops the loop at `seconds`: wait for that (stop() would request a stop at
    // once, and the loop, as fast as it can, had then run however many cycles fit before it: in
    // CI once too few to have read the master, a residual of 0).
    stack.loop().join();
    stack.stop();
    return stack.loop().snapshot();
}

} // namespace

class TestUiCalibration : public QObject {
    Q_OBJECT
private slots:
    void pinHashVectorAndRefusals()
    {
        // Fixed vector (computed independently with Python's hashlib.pbkdf2_hmac).
        const EngineerConfig e = EngineerConfig::forPin("1234", *fromHex("0011223344556677"), 1000).value();
        QCOMPARE(toHex(e.pinHash), std::string("0fca423ead8b570e6b34dcd222f4b91d7fdd35fa2587ee6a08fd21b6f969ab2a"));
        EngineerLogin login{std::optional<EngineerConfig>(e)};
        QVERIFY(login.available());
        QVERIFY(login.tryPin("1234") == EngineerLogin::Result::Accepted);
        QVERIFY(login.tryPin("1235") == EngineerLogin::Result::Refused);
        QCOMPARE(login.attemptsLeft(), 2);
        QVERIFY(login.message(EngineerLogin::Result::Refused).find("2 attempts left") != std::string::npos);
        // The same PIN under another salt is another hash: a stored hash with the wrong salt refuses it.
        EngineerConfig otherSalt = e;
        otherSalt.salt = *fromHex("0011223344556678");
        QVERIFY(!otherSalt.verifyPin("1234"));
        QVERIFY(EngineerConfig::forPin("1234", otherSalt.salt, 1000).value().pinHash != e.pinHash);
    }

    void threeWrongPinsLock()
    {
        EngineerLogin login{
            std::optional<EngineerConfig>(EngineerConfig::forPin("1234", *fromHex("0011223344556677"), 1000).value())};
        QVERIFY(login.tryPin("0000") == EngineerLogin::Result::Refused);
        QVERIFY(login.tryPin("1111") == EngineerLogin::Result::Refused);
        QVERIFY(login.tryPin("2222") == EngineerLogin::Result::Locked);
        QVERIFY(login.locked());
        // Locked: even the right PIN is refused now.
        QVERIFY(login.tryPin("1234") == EngineerLogin::Result::Locked);
        QVERIFY(login.message(EngineerLogin::Result::Locked).find("clinician") != std::string::npos);
    }

    void shippedConfigHasThePin()
    {
        EngineerLogin login(EngineerConfig::fromRoot(defaultConfig()).value());
        QVERIFY(login.tryPin("2468") == EngineerLogin::Result::Accepted);
        Json none = defaultConfig();
        none.erase("engineer");
        EngineerLogin noEntry(EngineerConfig::fromRoot(none).value());
        QVERIFY(!noEntry.available());
        QVERIFY(noEntry.tryPin("2468") == EngineerLogin::Result::NoEngineerEntry);
        QVERIFY(noEntry.message(EngineerLogin::Result::NoEngineerEntry).find("cannot be entered") != std::string::npos);
        std::string note;
        QVERIFY(!askEngineerPin(nullptr, noEntry, note)); // no dialog: refused with the reason
        QVERIFY(note.find("no engineer entry") != std::string::npos);
    }

    void pinDialogThreeAttempts()
    {
        EngineerLogin login{
            std::optional<EngineerConfig>(EngineerConfig::forPin("1234", *fromHex("0011223344556677"), 1000).value())};
        int shown = 0;
        QString lastMessage;
        // Types a wrong PIN into each dialog that opens.
        std::function<void()> answer = [&] {
            auto* d = qobject_cast<PinDialog*>(QApplication::activeModalWidget());
            if (!d) {
                QTimer::singleShot(10, answer);
                return;
            }
            QCOMPARE(d->pinField()->echoMode(), QLineEdit::Password);
            lastMessage = d->findChild<QLabel*>(QStringLiteral("pinMessage"))->text();
            ++shown;
            d->pinField()->setText(QStringLiteral("9999"));
            d->accept();
            if (shown < 3) QTimer::singleShot(10, answer);
        };
        QTimer::singleShot(10, answer);
        std::string note;
        QVERIFY(!askEngineerPin(nullptr, login, note));
        QCOMPARE(shown, 3);
        QVERIFY(lastMessage.contains(QStringLiteral("1 attempt left")));
        QVERIFY2(note.find("clinician role") != std::string::npos, note.c_str());
        QVERIFY(login.locked());

        // The right PIN at the second try.
        EngineerLogin again{
            std::optional<EngineerConfig>(EngineerConfig::forPin("1234", *fromHex("0011223344556677"), 1000).value())};
        int n = 0;
        std::function<void()> answer2 = [&] {
            auto* d = qobject_cast<PinDialog*>(QApplication::activeModalWidget());
            if (!d) {
                QTimer::singleShot(10, answer2);
                return;
            }
            d->pinField()->setText(++n == 1 ? QStringLiteral("4321") : QStringLiteral("1234"));
            d->accept();
            if (n < 2) QTimer::singleShot(10, answer2);
        };
        QTimer::singleShot(10, answer2);
        QVERIFY(askEngineerPin(nullptr, again, note));
        QCOMPARE(n, 2);
    }

    void fieldsHaveUnitsAndGroups()
    {
        const auto fields = calibrationFields(defaultConfig());
        const auto find = [&](const std::string& f) -> const CalibrationField* {
            for (const auto& x : fields)
                if (x.field == f) return &x;
            return nullptr;
        };
        const std::pair<const char*, const char*> expected[] = {{"master.chains[3].encoder_offset_deg", "deg"},
                                                                {"master.chains[0].encoder_direction", ""},
                                                                {"slave.base_radius_mm", "mm"},
                                                                {"slave.tilt_limit_deg", "deg"},
                                                                {"teleop.orientation_scale", ""},
                                                                {"force.tare_samples", ""},
                                                                {"force.scale", ""},
                                                                {"force.cutoff_hz", "Hz"},
                                                                {"teleop.haptics.velocity_cutoff_hz", "Hz"},
                                                                {"can.buses[1].data_bitrate_bps", "bit/s"},
                                                                {"can.nodes[10].range_n", "N"},
                                                                {"can.nodes[4].counts_per_mm", "counts/mm"},
                                                                {"can.period_us", "µs"}};
        for (const auto& [field, unit] : expected) {
            const CalibrationField* f = find(field);
            QVERIFY2(f, field);
            QVERIFY2(f->unit == unit, (std::string(field) + ": " + f->unit).c_str());
        }
        QCOMPARE(find("master.chains[1].encoder_direction")->group, std::string("Master chain 2"));
        QCOMPARE(find("force.scale")->group, std::string("Force sensor"));
        QVERIFY(!find("engineer.pin_pbkdf2_sha256")); // the PIN is not a calibration field
    }

    void invalidEditNamesFieldAndSavesNothing()
    {
        QTemporaryDir dir;
        const std::string path = copyConfig(dir);
        const std::string before = test::readFile(path);
        auto model = std::make_unique<CalibrationModel>(defaultConfig(), path);
        CalibrationModel& m = *model;
        // Out of range: the loader's own message (MasterGeometry::fromJson).
        auto p = m.stage("master.chains[1].encoder_direction", "0");
        QVERIFY(p.has_value());
        QCOMPARE(p->field, std::string("master.chains[1].encoder_direction"));
        QVERIFY2(p->reason.find("+1 or -1") != std::string::npos, p->reason.c_str());
        // Filter cut-off above Nyquist (ControlConfig's cross-check).
        m.discard();
        p = m.stage("force.cutoff_hz", "800");
        QVERIFY(p.has_value());
        QVERIFY2(p->field.rfind("force.cutoff_hz", 0) == 0, p->text().c_str());
        // A value that is not a number is not staged at all.
        m.discard();
        p = m.stage("slave.base_radius_mm", "6O");
        QVERIFY(p && p->field == "slave.base_radius_mm" && p->reason.find("not a number") != std::string::npos);
        QVERIFY(!m.stagedValue("slave.base_radius_mm"));
        m.discard();
        QVERIFY(!m.problem());

        // The panel shows it at once and refuses the review; nothing written.
        CalibrationPanel panel(std::move(model), "tester");
        bool asked = false;
        panel.setConfirmer([&](const std::vector<ConfigChange>&) { return asked = true; });
        QLineEdit* e = panel.editor("master.chains[2].encoder_offset_deg");
        QVERIFY(e);
        e->setText(QStringLiteral("2,5"));
        panel.stageFromEditor(QStringLiteral("master.chains[2].encoder_offset_deg"));
        // Named as the panel shows it (the column "Chain 3"), not by its JSON path.
        QVERIFY2(panel.problemLabel()->text().contains(QStringLiteral("Master chain 3 › encoder offset (deg)")),
                 qPrintable(panel.problemLabel()->text()));
        QVERIFY2(!panel.problemLabel()->text().contains(QStringLiteral("chains[")),
                 qPrintable(panel.problemLabel()->text()));
        QVERIFY(e->toolTip().contains(QStringLiteral("Master chain 3")));
        QVERIFY(!panel.reviewButton()->isEnabled());
        QVERIFY(!panel.reviewAndSave());
        QVERIFY(!asked);
        QCOMPARE(test::readFile(path), before);
        QVERIFY(!exists(path + ".bak"));
        QVERIFY(!exists(auditLogPathFor(path)));
        QVERIFY(e->styleSheet().contains(QStringLiteral("#ffd6d6")));
    }

    void fieldsAreNamedAsThePanelShowsThem()
    {
        const Json c = defaultConfig();
        QCOMPARE(displayFieldName(c, "master.chains[0].encoder_offset_deg"),
                 std::string("Master chain 1 › encoder offset (deg)"));
        QCOMPARE(displayFieldName(c, "can.buses[1].fd"), std::string("CAN buses › slave: CAN FD"));
        // Paths the panel does not list, segment by segment, one-based, named from the configuration.
        QCOMPARE(displayFieldName(c, "slave.legs[1]"), std::string("Slave › Leg 2"));
        QCOMPARE(displayFieldName(c, "can.nodes[3].kind"), std::string("CAN › Node master-joint-4 › kind"));
        QCOMPARE(displayFieldName(c, "master.chains[2]"), std::string("Master › Chain 3"));
        QCOMPARE(displayFieldName(c, "master.chains[9].alpha01_deg"), std::string("Master › Chain 10 › alpha01 (deg)"));
        QCOMPARE(displayFieldName(c, "phantom.layers[0].thickness_mm"),
                 std::string("Phantom › Layer skin › thickness (mm)"));
        // Paths inside a reason.
        QCOMPARE(displayPathsIn(c, "differs from chains[0] by 3 deg; see master.chains[3].elbow."),
                 std::string("differs from Chain 1 by 3 deg; see Master chain 4 › elbow."));
        QCOMPARE(displayPathsIn(c, "no path here: 1.5 mm"), std::string("no path here: 1.5 mm"));

        // The model refuses what the loaders do, the panel words it the person's way. A choice
        // outside its list is refused by name.
        QTemporaryDir dir;
        CalibrationModel m(c, copyConfig(dir));
        const auto p = m.stage("can.nodes[0].bus", "nowhere");
        QVERIFY(p && p->reason.find("not one of: master, slave") != std::string::npos);
        // The review lists the person's names; the saved file and the audit keep the JSON path.
        m.unstage("can.nodes[0].bus");
        QVERIFY(!m.stage("master.chains[1].encoder_offset_deg", "1.5").has_value());
        CalibrationReviewDialog review(m.changes(), QStringLiteral("rig.json"), c);
        QCOMPARE(review.table()->item(0, 0)->text(), QStringLiteral("Master chain 2 › encoder offset (deg)"));
        QVERIFY(review.table()->item(0, 0)->toolTip().contains(QStringLiteral("master.chains[1].encoder_offset_deg")));
        QCOMPARE(m.changes()[0].field, std::string("master.chains[1].encoder_offset_deg"));
    }

    void booleansAreCheckboxesAndEnumsComboBoxes()
    {
        QTemporaryDir dir;
        const std::string path = copyConfig(dir);
        CalibrationPanel panel(std::make_unique<CalibrationModel>(defaultConfig(), path), "eve");
        std::vector<ConfigChange> reviewed;
        panel.setConfirmer([&](const std::vector<ConfigChange>& c) {
            reviewed = c;
            return true;
        });
        // CAN FD: a checkbox showing the saved value, named for the person, the path in its description.
        QCheckBox* fd = panel.checkBox("can.buses[1].fd");
        QVERIFY(fd);
        QVERIFY(!panel.editor("can.buses[1].fd"));
        QVERIFY(fd->isChecked());
        QCOMPARE(fd->accessibleName(), QStringLiteral("CAN buses › slave: CAN FD"));
        QVERIFY(fd->accessibleDescription().contains(QStringLiteral("can.buses[1].fd")));
        // Every boolean field is a checkbox, every +1/-1 and every choice a combo box.
        for (const CalibrationField& f : panel.model().fields()) {
            if (f.kind == CalibrationValueKind::Boolean) QVERIFY2(panel.checkBox(f.field), f.field.c_str());
            if (f.kind == CalibrationValueKind::Sign || f.kind == CalibrationValueKind::Choice)
                QVERIFY2(panel.comboBox(f.field), f.field.c_str());
        }
        QComboBox* dir2 = panel.comboBox("master.chains[2].encoder_direction");
        QVERIFY(dir2);
        QCOMPARE(dir2->count(), 2);
        QCOMPARE(dir2->currentData().toString(), QStringLiteral("1"));
        QComboBox* bus = panel.comboBox("can.nodes[0].bus");
        QVERIFY(bus);
        QCOMPARE(bus->count(), 2);
        QCOMPARE(bus->currentText(), QStringLiteral("master"));
        QCOMPARE(bus->focusPolicy(), Qt::StrongFocus);

        // Unticking stages false; the combo stages -1 (an integer in the file).
        fd->setChecked(false);
        QCOMPARE(panel.model().stagedValue("can.buses[1].fd").value(), Json(false));
        dir2->setCurrentIndex(dir2->findData(QStringLiteral("-1")));
        emit dir2->activated(dir2->currentIndex());
        QCOMPARE(panel.model().stagedValue("master.chains[2].encoder_direction").value(), Json(-1));
        // Ticking back un-stages it.
        fd->setChecked(true);
        QVERIFY(!panel.model().stagedValue("can.buses[1].fd"));
        // Unticked again: the FD bus keeps its data bit rate, which the loaders' check refuses on a
        // classic bus, by name; nothing can be saved until that is resolved.
        fd->setChecked(false);
        QVERIFY(panel.model().problem());
        QVERIFY2(panel.model().problem()->text().find("data_bitrate_bps") != std::string::npos,
                 panel.model().problem()->text().c_str());
        fd->setChecked(true);
        QVERIFY2(!panel.model().problem(), panel.model().problem() ? panel.model().problem()->text().c_str() : "");
        QVERIFY(panel.reviewAndSave());
        const Json written = parseJsonText(test::readFile(path), path).value();
        QCOMPARE(written["can"]["buses"][1]["fd"], Json(true));
        QCOMPARE(written["master"]["chains"][2]["encoder_direction"], Json(-1));
        // Discard/saved values shown back in the widgets without staging anything.
        QVERIFY(fd->isChecked());
        QCOMPARE(dir2->currentData().toString(), QStringLiteral("-1"));
        QVERIFY(!panel.model().hasStaged());
    }

    void interdependentEditsValidateTogether()
    {
        QTemporaryDir dir;
        CalibrationModel m(defaultConfig(), copyConfig(dir));
        // The nominal plate distance above the old maximum is refused alone, accepted with the new maximum.
        QVERIFY(m.stage("slave.plate_distance_nominal_mm", "95").has_value());
        QVERIFY(!m.stage("slave.plate_distance_max_mm", "100").has_value());
        QCOMPARE(m.changes().size(), std::size_t(2));
        // Typing the saved value back un-stages the field.
        QVERIFY(m.stage("slave.plate_distance_max_mm", "90").has_value());
        QVERIFY(!m.stagedValue("slave.plate_distance_max_mm"));
    }

    void reviewConfirmSaveWritesFileBackupAndAudit()
    {
        QTemporaryDir dir;
        const std::string path = copyConfig(dir);
        const std::string original = test::readFile(path);
        CalibrationPanel panel(std::make_unique<CalibrationModel>(defaultConfig(), path), "eve");
        std::vector<ConfigChange> reviewed;
        panel.setConfirmer([&](const std::vector<ConfigChange>& c) {
            reviewed = c;
            return true;
        });
        QSignalSpy saved(&panel, &CalibrationPanel::saved);
        const auto type = [&](const char* field, const char* text) {
            QLineEdit* e = panel.editor(field);
            QVERIFY2(e, field);
            e->setText(QString::fromLatin1(text));
            panel.stageFromEditor(QString::fromLatin1(field));
        };
        type("force.scale", "0.8");
        type("master.chains[1].encoder_offset_deg", "2.5");
        type("can.nodes[0].id", "0x21");
        QVERIFY(panel.reviewButton()->isEnabled());
        const auto t0 = std::chrono::system_clock::now();
        QVERIFY(panel.reviewAndSave());
        QCOMPARE(saved.count(), 1);
        // Review lists field, old, new in field order.
        QCOMPARE(reviewed.size(), std::size_t(3));
        QCOMPARE(reviewed[0].field, std::string("master.chains[1].encoder_offset_deg"));
        QCOMPARE(reviewed[0].oldValue.get<double>(), 0.0);
        QCOMPARE(reviewed[0].newValue.get<double>(), 2.5);
        QCOMPARE(reviewed[1].field, std::string("force.scale"));
        QCOMPARE(reviewed[2].newValue.get<std::string>(), std::string("0x21"));

        // The file: the new values, everything else as it was; the previous file as .bak.
        const Json written = parseJsonText(test::readFile(path), path).value();
        QCOMPARE(written["master"]["chains"][1]["encoder_offset_deg"].get<double>(), 2.5);
        QCOMPARE(written["force"]["scale"].get<double>(), 0.8);
        QCOMPARE(written["can"]["nodes"][0]["id"].get<std::string>(), std::string("0x21"));
        Json expected = defaultConfig();
        expected["master"]["chains"][1]["encoder_offset_deg"] = 2.5;
        expected["force"]["scale"] = 0.8;
        expected["can"]["nodes"][0]["id"] = "0x21";
        QVERIFY(written == expected);
        QCOMPARE(test::readFile(path + ".bak"), original);
        QVERIFY(test::readFile(path).find("\"schema_version\"") < test::readFile(path).find("\"master\""));

        // The audit log: one line per change, who / when / field / old / new.
        const std::string log = test::readFile(auditLogPathFor(path));
        std::vector<Json> lines;
        std::istringstream in(log);
        for (std::string l; std::getline(in, l);)
            lines.push_back(Json::parse(l));
        QCOMPARE(lines.size(), std::size_t(3));
        QCOMPARE(lines[0]["who"].get<std::string>(), std::string("eve"));
        QCOMPARE(lines[0]["field"].get<std::string>(), std::string("master.chains[1].encoder_offset_deg"));
        QCOMPARE(lines[0]["old"].get<double>(), 0.0);
        QCOMPARE(lines[0]["new"].get<double>(), 2.5);
        QCOMPARE(lines[2]["old"].get<std::string>(), std::string("0x01"));
        const std::string when = lines[0]["when"].get<std::string>();
        QVERIFY2(when.size() == 20 && when[10] == 'T' && when.back() == 'Z', when.c_str());
        QVERIFY(when >= isoUtc(t0 - std::chrono::seconds(1)) && when <= isoUtc(std::chrono::system_clock::now()));

        // No stack: saved, applied at the next start.
        QVERIFY(panel.applyPending());
        QVERIFY(panel.statusLabel()->text().contains(QStringLiteral("next start")));
        QVERIFY(!panel.model().hasStaged());
        QCOMPARE(panel.model().currentValue("force.scale").get<double>(), 0.8);

        // A second save appends to the log and keeps the last file as .bak.
        const std::string first = test::readFile(path);
        type("force.scale", "0.9");
        QVERIFY(panel.reviewAndSave());
        QCOMPARE(test::readFile(path + ".bak"), first);
        QVERIFY(test::readFile(auditLogPathFor(path)).starts_with(log));
    }

    void cancelChangesNothing()
    {
        QTemporaryDir dir;
        const std::string path = copyConfig(dir);
        const std::string before = test::readFile(path);
        CalibrationPanel panel(std::make_unique<CalibrationModel>(defaultConfig(), path), "eve");
        int asked = 0;
        panel.setConfirmer([&](const std::vector<ConfigChange>& c) {
            ++asked;
            return c.empty(); // cancels
        });
        QLineEdit* e = panel.editor("teleop.orientation_scale");
        e->setText(QStringLiteral("3"));
        panel.stageFromEditor(QStringLiteral("teleop.orientation_scale"));
        QVERIFY(!panel.reviewAndSave());
        QCOMPARE(asked, 1);
        QCOMPARE(test::readFile(path), before);
        QVERIFY(!exists(path + ".bak"));
        QVERIFY(!exists(auditLogPathFor(path)));
        QVERIFY(panel.model().stagedValue("teleop.orientation_scale").has_value()); // still staged
        panel.discardChanges();
        QVERIFY(!panel.model().hasStaged());
        QCOMPARE(e->text(), QStringLiteral("2.0"));
    }

    void fileChangedOnDiskIsNotOverwritten()
    {
        QTemporaryDir dir;
        const std::string path = copyConfig(dir);
        CalibrationModel m(defaultConfig(), path);
        QVERIFY(!m.stage("force.scale", "0.7"));
        Json other = defaultConfig();
        other["safety"]["force_limit_n"] = 7;
        std::ofstream(path) << other.dump(2);
        const std::string before = test::readFile(path);
        const auto saved = m.save("eve");
        QVERIFY(!saved.ok());
        QVERIFY2(saved.error().message().find("changed on disk") != std::string::npos, saved.error().message().c_str());
        QCOMPARE(test::readFile(path), before);
        QVERIFY(!exists(auditLogPathFor(path)));
    }

    void zeroingMath()
    {
        std::mt19937 rng(7);
        std::uniform_real_distribution<double> offset(-deg2rad(170), deg2rad(170));
        std::uniform_real_distribution<double> error(-deg2rad(5), deg2rad(5));
        for (int trial = 0; trial < 20; ++trial) {
            MasterGeometry truth = MasterGeometry::defaults();
            for (int m = 0; m < 4; ++m) {
                truth.chains[static_cast<std::size_t>(m)].encoderOffset = offset(rng);
                truth.chains[static_cast<std::size_t>(m)].encoderDirection = (trial + m) % 2 ? -1 : 1;
            }
            MasterGeometry config = truth;
            for (auto& c : config.chains)
                c.encoderOffset = wrapAngle(c.encoderOffset + error(rng)); // mis-calibrated
            const auto phi = measuredAtHome(truth, config);
            const EncoderZeroing z = zeroEncodersAtHome(config, phi).value();
            for (std::size_t m = 0; m < 4; ++m) {
                QVERIFY(std::abs(wrapAngle(z.newOffset[m] - truth.chains[m].encoderOffset)) < 1e-12);
                QVERIFY(std::abs(wrapAngle(z.correction[m] -
                                           (truth.chains[m].encoderOffset - config.chains[m].encoderOffset))) < 1e-12);
            }
            // The corrected configuration reads the home pose with no redundant-chain residual.
            MasterGeometry fixed = config;
            for (std::size_t m = 0; m < 4; ++m)
                fixed.chains[m].encoderOffset = z.newOffset[m];
            QVERIFY(residualOf(fixed, measuredAtHome(truth, fixed)) < 1e-10);
        }
        // The known case: chain 2's configured offset 2 deg too large -> the correction is -2 deg.
        MasterGeometry truth = MasterGeometry::defaults();
        MasterGeometry config = truth;
        config.chains[1].encoderOffset = deg2rad(2);
        const EncoderZeroing z = zeroEncodersAtHome(config, measuredAtHome(truth, config)).value();
        QVERIFY(std::abs(rad2deg(z.correction[1]) + 2) < 1e-9);
        QVERIFY(std::abs(z.correction[0]) < 1e-12);
        QVERIFY(std::abs(rad2deg(z.largestCorrection) - 2) < 1e-9);
        // Staged as edits of the four offsets (only chain 2 differs from the saved value).
        QTemporaryDir dir;
        Json cfg = defaultConfig();
        cfg["master"]["chains"][1]["encoder_offset_deg"] = 2;
        CalibrationModel model(cfg, copyConfig(dir, &cfg));
        model.stageZeroing(z);
        QCOMPARE(model.changes().size(), std::size_t(1));
        QCOMPARE(model.changes()[0].field, std::string("master.chains[1].encoder_offset_deg"));
        QVERIFY(std::abs(model.changes()[0].newValue.get<double>()) < 1e-6);
        QVERIFY(!model.problem());
    }

    void zeroingOnTheSimulatedRig()
    {
        // The rig's encoders are mounted as the shipped configuration says; the console's
        // configuration has chain 3's offset 2 deg off and chain 2's direction reversed with a
        // matching offset (the truth: direction -1, offset 30 deg).
        Json truth = defaultConfig();
        truth["master"]["chains"][1]["encoder_direction"] = -1;
        truth["master"]["chains"][1]["encoder_offset_deg"] = 30;
        Json console = truth;
        console["master"]["chains"][2]["encoder_offset_deg"] = 2;
        const ControlSnapshot before = runAtHome(console, truth, 0.3);
        const double residualBefore = before.sample.masterResidual;
        QVERIFY2(residualBefore > 1e-4, std::to_string(residualBefore).c_str());

        const MasterGeometry consoleGeometry = MasterGeometry::fromJson(JsonReader(console, "").object("master"));
        const EncoderZeroing z = zeroEncodersAtHome(consoleGeometry, before.sample.masterJoint).value();
        QVERIFY2(std::abs(rad2deg(z.correction[2]) + 2) < 0.01, std::to_string(rad2deg(z.correction[2])).c_str());
        QVERIFY(std::abs(rad2deg(z.correction[1])) < 0.01);
        QVERIFY(std::abs(rad2deg(z.newOffset[1]) - 30) < 0.01);

        QTemporaryDir dir;
        CalibrationModel model(console, copyConfig(dir, &console));
        model.stageZeroing(z);
        QVERIFY(!model.problem());
        const Json fixed = model.candidate();
        // The console with the zeroed offsets on the same rig: the residual is back near 0.
        const ControlSnapshot after = runAtHome(fixed, truth, 0.3);
        QVERIFY2(after.sample.masterResidual < residualBefore * 0.02,
                 (std::to_string(after.sample.masterResidual) + " vs " + std::to_string(residualBefore)).c_str());
        QVERIFY(std::abs(after.sample.masterMu[0]) < deg2rad(0.05));
        QVERIFY(std::abs(after.sample.masterMu[1]) < deg2rad(0.05));
        QVERIFY(std::abs(after.sample.masterMu[2]) < deg2rad(0.05));
    }
};

QTEST_MAIN(TestUiCalibration)
#include "tst_ui_calibration.moc"
