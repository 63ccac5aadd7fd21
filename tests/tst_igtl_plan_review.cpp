// The clinician's side of the OpenIGTLink link (issue 13): libopenigtlink's own ClientSocket and
// TransformMessage / StatusMessage (not the project's code) send plans to a running console stack
// (simulated rig, real-time loop); the plan review (app/console/plan_review) holds them and the
// real PlanReviewPanel's buttons, clicked with QTest, apply or reject them. Nothing received moves
// the robot: the slave's commanded pose stays as it was until the clinician applies, and applying
// only sets the target (the rig stays Ready: the operator still engages). Reject and stale answers,
// TargetToImage through the registration (none: "no-registration"), the session's record, and the
// link's counters in the status panel.
#include "app/console/console_controller.hpp"
#include "app/console/console_stack.hpp"
#include "app/console/igtl_link.hpp"
#include "app/console/plan_review.hpp"
#include "app/window/console_window.hpp"
#include "core/config/config_paths.hpp"
#include "core/session/session_reader.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"
#include "ui/plan_review_panel.hpp"
#include "ui/report/writer.hpp"
#include "ui/status_panel.hpp"

#include <QGroupBox>
#include <QHeaderView>
#include <QLabel>
#include <QProcess>
#include <QPushButton>
#include <QRegularExpression>
#include <QTemporaryDir>
#include <QTreeWidget>
#include <QtTest>
#include <arpa/inet.h>
#include <atomic>
#include <igtlClientSocket.h>
#include <igtlMessageHeader.h>
#include <igtlStatusMessage.h>
#include <igtlTransformMessage.h>
#include <mutex>
#include <netinet/in.h>
#include <sys/socket.h>
#include <thread>
#include <unistd.h>

using namespace ns;

namespace {

struct Reply {
    std::string device;
    int code = 0;
    std::string name, message;
};

/// A navigation client on libopenigtlink alone: sends TRANSFORMs, and on its own thread reads
/// what the console sends, keeping every STATUS it could unpack (CRC checked by the library).
class LibraryClient {
public:
    explicit LibraryClient(int port) : socket_(::igtl::ClientSocket::New())
    {
        connected_ = socket_->ConnectToServer("127.0.0.1", port) == 0;
        socket_->SetReceiveTimeout(200);
        if (connected_) reader_ = std::thread([this] { read(); });
    }
    ~LibraryClient()
    {
        stop_ = true;
        if (reader_.joinable()) reader_.join();
        socket_->CloseSocket();
    }
    bool connected() const { return connected_; }
    /// A TRANSFORM with the identity rotation at `mm` (the wire's unit).
    void sendTransform(const std::string& device, double x, double y, double z, bool rotateZ90 = false)
    {
        auto m = ::igtl::TransformMessage::New();
        m->SetDeviceName(device.c_str());
        ::igtl::Matrix4x4 t;
        ::igtl::IdentityMatrix(t);
        if (rotateZ90) {
            t[0][0] = 0, t[0][1] = -1, t[1][0] = 1, t[1][1] = 0;
        }
        t[0][3] = static_cast<float>(x), t[1][3] = static_cast<float>(y), t[2][3] = static_cast<float>(z);
        m->SetMatrix(t);
        m->Pack();
        socket_->Send(m->GetPackPointer(), m->GetPackSize());
    }
    /// The latest STATUS for `device` whose error name is `name` ("" = any).
    std::optional<Reply> reply(const std::string& device, const std::string& name = "") const
    {
        std::lock_guard lock(mutex_);
        for (auto it = replies_.rbegin(); it != replies_.rend(); ++it)
            if (it->device == device && (name.empty() || it->name == name)) return *it;
        return std::nullopt;
    }
    int count(const std::string& device, const std::string& name) const
    {
        std::lock_guard lock(mutex_);
        return static_cast<int>(std::count_if(replies_.begin(), replies_.end(),
                                              [&](const Reply& r) { return r.device == device && r.name == name; }));
    }

private:
    void read()
    {
        while (!stop_) {
            auto header = ::igtl::MessageHeader::New();
            header->InitPack();
            if (socket_->Receive(header->GetPackPointer(), header->GetPackSize()) != header->GetPackSize()) continue;
            header->Unpack();
            if (std::string(header->GetDeviceType()) != "STATUS") {
                socket_->Skip(header->GetBodySizeToRead(), 0);
                continue;
            }
            auto status = ::igtl::StatusMessage::New();
            status->SetMessageHeader(header);
            status->AllocatePack();
            socket_->Receive(status->GetPackBodyPointer(), status->GetPackBodySize());
            if (!(status->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY)) continue;
            std::lock_guard lock(mutex_);
            replies_.push_back(
                {header->GetDeviceName(), status->GetCode(), status->GetErrorName(), status->GetStatusString()});
        }
    }

    ::igtl::ClientSocket::Pointer socket_;
    bool connected_ = false;
    std::atomic<bool> stop_{false};
    std::thread reader_;
    mutable std::mutex mutex_;
    std::vector<Reply> replies_;
};

QString rowText(const ui::PlanReviewPanel& panel, int row)
{
    const QTreeWidgetItem* item = panel.planList()->topLevelItem(row);
    if (!item) return {};
    QStringList cells;
    for (int c = 0; c < panel.planList()->columnCount(); ++c)
        cells << item->text(c);
    return cells.join(" | ");
}

bool sameCommand(const ControlSample& a, const ControlSample& b)
{
    for (std::size_t i = 0; i < 4; ++i)
        if (std::abs(a.legTarget[i] - b.legTarget[i]) > 1e-9) return false;
    return std::abs(a.needleDepthTarget - b.needleDepthTarget) <= 1e-9;
}

std::vector<std::string> navigationNotes(const std::string& session)
{
    std::vector<std::string> out;
    const SessionReader reader = test::valueOf(SessionReader::open(session));
    for (const SessionEvent& e : reader.events())
        if (e.kind == SessionEventKind::Note && std::string(e.reason).rfind("navigation link ", 0) == 0)
            out.emplace_back(e.reason);
    return out;
}

bool anyContains(const std::vector<std::string>& lines, const std::string& part)
{
    return std::any_of(lines.begin(), lines.end(),
                       [&](const std::string& l) { return l.find(part) != std::string::npos; });
}

} // namespace

class TstIgtlPlanReview : public QObject {
    Q_OBJECT
    Json config_;
    QTemporaryDir dir_;

    app::ConsoleStackOptions options(int port, const QString& session)
    {
        app::ConsoleStackOptions o;
        o.realTimeScheduling = false;
        o.igtl = std::to_string(port);
        o.record = true;
        o.session.path = dir_.filePath(session).toStdString();
        return o;
    }

private slots:
    void initTestCase() { config_ = parseJsonText(test::readFile(defaultRigConfigPath()), "default").value(); }
    void appliedOnlyByThePanelsButton();
    void rejectedThenStale();
    void imageTargetsNeedARegistration();
    void linkCountersInTheStatusPanel();
};

void TstIgtlPlanReview::appliedOnlyByThePanelsButton()
{
    const int port = test::freeTcpPort();
    app::ConsoleStack stack(options(port, "apply.nss"));
    NS_VERIFY_OK(stack.start(config_));
    QVERIFY(stack.planReview());
    stack.controller()->start();
    ui::PlanReviewPanel panel;
    app::connectPlanReview(*stack.planReview(), panel);
    QVERIFY(!panel.applyButton()->isEnabled()); // nothing held
    QTRY_VERIFY(stack.controller()->snapshot().state == SafetyState::Ready);
    const ControlSample before = stack.controller()->snapshot().sample;

    LibraryClient client(port);
    QVERIFY(client.connected());
    client.sendTransform("TargetToRobot", 6, -4, -40);
    QTRY_VERIFY(client.reply("TargetToRobot").has_value());
    const Reply held = *client.reply("TargetToRobot");
    QVERIFY2(held.name == "awaiting-confirm", (held.name + ": " + held.message).c_str());
    QCOMPARE(held.code, 1);
    QTRY_COMPARE(stack.planReview()->held().size(), std::size_t{1});
    const QString row = rowText(panel, 0);
    QVERIFY2(row.startsWith("127.0.0.1:") && row.contains("| TargetToRobot | (6.0, -4.0, -40.0) mm | reachable"),
             qPrintable(row));
    QVERIFY(panel.applyButton()->isEnabled());
    // The whole target is readable: its column fits its text at any window size (with the
    // header's default width the person case saw "(6.0, -4.0, ..." in the console).
    QCOMPARE(panel.planList()->header()->sectionResizeMode(2), QHeaderView::ResizeToContents);
    QCOMPARE(panel.applyButton()->accessibleName(), QString("Apply plan"));
    QCOMPARE(panel.rejectButton()->accessibleName(), QString("Reject plan"));

    // Held for a while: nothing set, nothing commanded.
    QTest::qWait(300);
    ControlSnapshot now = stack.controller()->snapshot();
    QVERIFY(!now.targetSet);
    QVERIFY(now.step == ProcedureStep::SetTargetAndEntry);
    QVERIFY(sameCommand(before, now.sample));

    QTest::mouseClick(panel.applyButton(), Qt::LeftButton);
    QTRY_VERIFY(client.reply("TargetToRobot", "applied").has_value());
    const Reply applied = *client.reply("TargetToRobot", "applied");
    QCOMPARE(applied.code, 1);
    QVERIFY2(applied.message.find("(6.0, -4.0, -40.0) mm") != std::string::npos, applied.message.c_str());
    QTRY_VERIFY(stack.controller()->snapshot().targetSet);
    now = stack.controller()->snapshot();
    QVERIFY((Vec3(now.target[0], now.target[1], now.target[2]) - Vec3(0.006, -0.004, -0.04)).norm() < 1e-6);
    QVERIFY(stack.planReview()->held().empty());
    QVERIFY(panel.noteLabel()->text().contains("Applied #1 TargetToRobot"));
    // Only the target: the rig is not engaged and the slave holds where it was.
    QTest::qWait(300);
    now = stack.controller()->snapshot();
    QVERIFY2(now.state == SafetyState::Ready, toString(now.state));
    QVERIFY(sameCommand(before, now.sample));
    const std::string session = stack.recording()->path();
    stack.stop();
    const auto notes = navigationNotes(session);
    QVERIFY(anyContains(notes, "navigation link #1 TargetToRobot from 127.0.0.1:"));
    QVERIFY(anyContains(notes, "(6.0, -4.0, -40.0) mm, reachable"));
    QVERIFY(anyContains(notes, "navigation link #1 TargetToRobot applied: applied by the clinician"));
}

void TstIgtlPlanReview::rejectedThenStale()
{
    const int port = test::freeTcpPort();
    app::ConsoleStack stack(options(port, "reject.nss"));
    NS_VERIFY_OK(stack.start(config_));
    stack.controller()->start();
    ui::PlanReviewPanel panel;
    app::connectPlanReview(*stack.planReview(), panel);
    QTRY_VERIFY(stack.controller()->snapshot().state == SafetyState::Ready);
    LibraryClient client(port);
    QVERIFY(client.connected());
    client.sendTransform("TargetToRobot", 0, 0, -30);
    client.sendTransform("TargetToRobot", 2, 0, -35);
    client.sendTransform("TargetToRobot", 60, 0, -40); // beyond the tilt cone: refused on arrival
    QTRY_COMPARE(stack.planReview()->held().size(), std::size_t{2});
    QTRY_VERIFY(client.reply("TargetToRobot", "out-of-workspace").has_value());
    QVERIFY(client.reply("TargetToRobot", "out-of-workspace")->message.find("tilt") != std::string::npos);
    // The refused one is shown below the held ones with its reason, and cannot be selected.
    QTRY_COMPARE(panel.planList()->topLevelItemCount(), 3);
    const QString refusedRow = rowText(panel, 2);
    QVERIFY2(refusedRow.contains("| TargetToRobot | (60.0, 0.0, -40.0) mm | Refused: out-of-workspace: tilt-limit: "
                                 "the direction entry -> target is 56.31 deg"),
             qPrintable(refusedRow));
    QVERIFY(!(panel.planList()->topLevelItem(2)->flags() & Qt::ItemIsSelectable));
    QVERIFY(panel.planList()->topLevelItem(0)->flags() & Qt::ItemIsSelectable);

    // The second row selected, rejected.
    panel.planList()->setCurrentItem(panel.planList()->topLevelItem(1));
    QCOMPARE(panel.currentPlan(), stack.planReview()->held()[1].id);
    QTest::mouseClick(panel.rejectButton(), Qt::LeftButton);
    QTRY_VERIFY(client.reply("TargetToRobot", "rejected").has_value());
    QVERIFY(client.reply("TargetToRobot", "rejected")->message.find("rejected by clinician") != std::string::npos);
    QCOMPARE(stack.planReview()->held().size(), std::size_t{1});
    QVERIFY(!stack.planReview()->reject(999).ok());

    // The operator types a target: the step leaves planning and the held plan goes stale.
    stack.controller()->setTarget(0.0, 0.0, -0.05);
    QTRY_VERIFY(client.reply("TargetToRobot", "stale").has_value());
    QVERIFY(client.reply("TargetToRobot", "stale")->message.find("left step SetTargetAndEntry") != std::string::npos);
    QVERIFY(stack.planReview()->held().empty());
    QVERIFY(!panel.applyButton()->isEnabled());
    QCOMPARE(client.count("TargetToRobot", "applied"), 0);
    // Nothing held: "No plan waiting", the refusal still shown under it; nothing to apply.
    QTRY_COMPARE(panel.planList()->topLevelItemCount(), 2);
    QVERIFY2(rowText(panel, 0).contains("No plan waiting"), qPrintable(rowText(panel, 0)));
    QVERIFY2(rowText(panel, 1).contains("Refused: out-of-workspace"), qPrintable(rowText(panel, 1)));
    QCOMPARE(panel.currentPlan(), std::uint64_t{0});
    QVERIFY(!panel.rejectButton()->isEnabled());
    // A plan sent now is refused for the step.
    client.sendTransform("TargetToRobot", 0, 0, -30);
    QTRY_VERIFY(client.reply("TargetToRobot", "wrong-step").has_value());
    QTRY_VERIFY2(rowText(panel, 2).contains("Refused: wrong-step: "), qPrintable(rowText(panel, 2)));
    QTRY_COMPARE(stack.igtl()->stats().plansRefused, std::uint64_t{2});
    const std::string session = stack.recording()->path();
    QTest::qWait(100); // the last plan's record is taken at the next poll
    stack.stop();
    const auto notes = navigationNotes(session);
    QVERIFY(anyContains(notes, "#2 TargetToRobot rejected: rejected by clinician"));
    QVERIFY(anyContains(notes, "#1 TargetToRobot stale: the procedure left step SetTargetAndEntry"));
    QVERIFY(anyContains(notes, "#3 TargetToRobot from 127.0.0.1:"));
    QVERIFY(anyContains(notes, "refused: out-of-workspace"));
    QVERIFY(anyContains(notes, "refused: wrong-step"));
    // #1, #2 held; #3 refused; #2 rejected; #1 stale; #4 refused; the long ones go on in "... " notes.
    QCOMPARE(std::count_if(notes.begin(), notes.end(),
                           [](const std::string& n) { return n.rfind("navigation link #", 0) == 0; }),
             6);
    QVERIFY(anyContains(notes, "navigation link ... "));
    for (const std::string& n : notes)
        QVERIFY2(n.size() <= 119, n.c_str());
    std::string joined; // the notes with their continuations put back together
    for (const std::string& n : notes)
        joined += n.rfind("navigation link ... ", 0) == 0 ? " " + n.substr(20) : "\n" + n;
    QVERIFY2(joined.find("#3 TargetToRobot from 127.0.0.1:") != std::string::npos &&
                 joined.find("refused: out-of-workspace: tilt-limit: the direction entry -> target is 56.31 deg from "
                             "the slave's axis, beyond the tilt limit 25.00 deg by 31.31 deg") != std::string::npos,
             joined.c_str());

    // The report's Navigation link section and `needlesteer session info`'s navigation_link list.
    ui::ReportOptions ro;
    ro.pdfPath = dir_.filePath("reject.pdf");
    {
        const SessionReader reader = test::valueOf(SessionReader::open(session));
        QVERIFY(test::valueOf(ui::writeSessionReport(reader, ro)) >= 3);
    }
    QProcess pdf;
    pdf.start("pdftotext", {ro.pdfPath, "-"});
    QVERIFY(pdf.waitForFinished(60000) && pdf.exitCode() == 0);
    const QString text = QString::fromUtf8(pdf.readAllStandardOutput()).simplified();
    QVERIFY(text.contains("Navigation link Plans received over OpenIGTLink"));
    QVERIFY2(text.contains("#2 TargetToRobot rejected: rejected by clinician"), qPrintable(text.right(1500)));
    QVERIFY(text.contains("#1 TargetToRobot stale: the procedure left step SetTargetAndEntry"));
    const test::ProcessResult info = test::runCli({"session", "info", session});
    QCOMPARE(info.exitCode, 0);
    const Json j = parseJsonText(info.out, "session info").value();
    QVERIFY(j["navigation_link"].is_array());
    QCOMPARE(j["navigation_link"].size(), notes.size());
    bool rejected = false;
    for (const Json& e : j["navigation_link"]) {
        QVERIFY(e["time_s"].is_number() && e["time_s"].get<double>() > 0);
        rejected = rejected || e["text"].get<std::string>() == "#2 TargetToRobot rejected: rejected by clinician";
    }
    QVERIFY(rejected);
}

void TstIgtlPlanReview::imageTargetsNeedARegistration()
{
    const int port = test::freeTcpPort();
    app::ConsoleStack stack(options(port, "image.nss"));
    NS_VERIFY_OK(stack.start(config_));
    stack.controller()->start();
    ui::PlanReviewPanel panel;
    app::connectPlanReview(*stack.planReview(), panel);
    LibraryClient client(port);
    QVERIFY(client.connected());
    client.sendTransform("TargetToImage", 10, 20, 30);
    QTRY_VERIFY(client.reply("TargetToImage").has_value());
    QCOMPARE(client.reply("TargetToImage")->name, std::string("no-registration"));

    // The console's registration (LPS -> robot: a translation): RAS (10, 20, 30) is LPS (-10, -20, 30).
    stack.planReview()->setConsoleRegistration(
        app::rasToRobotFromLps(Eigen::Matrix3d::Identity(), Vec3(0.012, 0.016, -0.07)));
    client.sendTransform("TargetToImage", 10, 20, 30);
    QTRY_COMPARE(stack.planReview()->held().size(), std::size_t{1});
    QVERIFY((stack.planReview()->held()[0].target - Vec3(0.002, -0.004, -0.04)).norm() < 1e-6);
    QVERIFY2(rowText(panel, 0).contains("TargetToImage | (2.0, -4.0, -40.0) mm | reachable"),
             qPrintable(rowText(panel, 0)));
    QTest::mouseClick(panel.rejectButton(), Qt::LeftButton);
    QTRY_VERIFY(client.reply("TargetToImage", "rejected").has_value());

    // A received ImageToRobot, applied by the clinician, takes precedence: RAS rotated 90 deg about z.
    client.sendTransform("ImageToRobot", 0, 0, -40, true);
    QTRY_COMPARE(stack.planReview()->held().size(), std::size_t{1});
    QVERIFY(rowText(panel, 0).contains("ImageToRobot | image-to-robot registration"));
    QTest::mouseClick(panel.applyButton(), Qt::LeftButton);
    QTRY_VERIFY(client.reply("ImageToRobot", "applied").has_value());
    QVERIFY(stack.igtl()->registration().has_value());
    client.sendTransform("TargetToImage", 5, 0, 0); // -> robot (0, 5, -40) mm
    QTRY_COMPARE(stack.planReview()->held().size(), std::size_t{1});
    QVERIFY((stack.planReview()->held()[0].target - Vec3(0, 0.005, -0.04)).norm() < 1e-6);
    QTest::mouseClick(panel.applyButton(), Qt::LeftButton);
    QTRY_VERIFY(client.reply("TargetToImage", "applied").has_value());
    QTRY_VERIFY(stack.controller()->snapshot().targetSet);
    const auto t = stack.controller()->snapshot().target;
    QVERIFY((Vec3(t[0], t[1], t[2]) - Vec3(0, 0.005, -0.04)).norm() < 1e-6);
}

void TstIgtlPlanReview::linkCountersInTheStatusPanel()
{
    const int port = test::freeTcpPort();
    app::ConsoleStack stack(options(port, "status.nss"));
    NS_VERIFY_OK(stack.start(config_));
    ui::StatusPanel panel;
    panel.show();
    QVERIFY(!panel.linkBox()->isVisible()); // the link is not drawn before the first poll
    app::ConsoleController* c = stack.controller();
    QObject::connect(c, &app::ConsoleController::polled, &panel, [&] { panel.setState(c->viewState().status); });
    c->start();
    QTRY_VERIFY(panel.linkBox()->isVisible());
    QCOMPARE(panel.linkClientsLabel()->accessibleName(), QString("Navigation link clients"));
    QCOMPARE(panel.linkSentLabel()->accessibleName(), QString("Navigation link messages sent"));
    QCOMPARE(panel.linkDroppedLabel()->accessibleName(), QString("Navigation link messages dropped"));
    QCOMPARE(panel.linkErrorsLabel()->accessibleName(), QString("Navigation link protocol errors"));
    const QString where = "127.0.0.1:" + QString::number(port);
    QTRY_COMPARE(panel.linkClientsLabel()->text(), where + ": 0 client(s) connected");
    {
        LibraryClient client(port);
        QVERIFY(client.connected());
        QTRY_COMPARE(panel.linkClientsLabel()->text(), where + ": 1 client(s) connected");
        const QRegularExpression sent("^Messages sent: (\\d+); plans received: 0, 0 refused$");
        QTRY_VERIFY(sent.match(panel.linkSentLabel()->text()).hasMatch() &&
                    sent.match(panel.linkSentLabel()->text()).captured(1).toInt() >= 50); // ~9 messages a tick
        QCOMPARE(panel.linkDroppedLabel()->text(), QString("Messages dropped (a client's queue full): 0"));

        // A client that sends garbage is closed for it; the good one stays.
        const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
        sockaddr_in sa{};
        sa.sin_family = AF_INET;
        sa.sin_port = htons(static_cast<std::uint16_t>(port));
        sa.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
        QCOMPARE(::connect(fd, reinterpret_cast<sockaddr*>(&sa), sizeof sa), 0);
        const std::vector<std::uint8_t> garbage(600, 0xA5);
        QCOMPARE(::send(fd, garbage.data(), garbage.size(), MSG_NOSIGNAL), ssize_t(garbage.size()));
        QTRY_COMPARE(panel.linkErrorsLabel()->text(),
                     QString("Protocol errors: 1 connection(s) closed (malformed stream), 0 message(s) skipped"));
        ::close(fd);
        QTRY_COMPARE(panel.linkClientsLabel()->text(), where + ": 1 client(s) connected");
        client.sendTransform("TargetToRobot", 60, 0, -40); // refused: out of the workspace
        QTRY_VERIFY(panel.linkSentLabel()->text().endsWith("plans received: 1, 1 refused"));
        QVERIFY(panel.visibleText().contains("Protocol errors: 1 connection(s) closed"));
    }
    QTRY_COMPARE(panel.linkClientsLabel()->text(), where + ": 0 client(s) connected");
}

QTEST_MAIN(TstIgtlPlanReview)
#include "tst_igtl_plan_review.moc"
