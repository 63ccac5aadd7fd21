#include "app/window/console_runtime.hpp"

#include "app/console/console_controller.hpp"
#include "app/console/plan_review.hpp"
#include "app/window/console_window.hpp"
#include "core/config/config_error.hpp"
#include "hardware/rig/rig_stack.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "ui/diagnostics_panel.hpp"
#include "ui/main_window.hpp"
#include "ui/plan_review_panel.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QDockWidget>
#include <filesystem>

namespace ns::app {

ConsoleRuntime::ConsoleRuntime(ui::MainWindow& window, ConsoleRuntimeOptions options, QObject* parent)
    : QObject(parent), window_(window), stack_(std::move(options))
{
}

ConsoleRuntime::~ConsoleRuntime()
{
    stop();
}

bool ConsoleRuntime::start(const Json& config)
{
    stop();
    error_.clear();
    if (const Status started = stack_.start(config); !started.ok()) {
        error_ = started.error().message();
        return false;
    }
    for (const std::string& w : stack_.warnings())
        emit warning(QString::fromStdString(w));
    ConsoleController* controller = stack_.controller();
    connectWindow(*controller, window_);
    if (stack_.simStack())
        connectHand();
    else if (hand_)
        hand_->hide(); // the operator's hand is the real master here
    connectDiagnostics();
    attachPlanReview();
    controller->poll();
    controller->start();
    config_ = config;
    emit started();
    return true;
}

void ConsoleRuntime::connectHand()
{
    sim::SimStack& sim = *stack_.simStack();
    if (!hand_) {
        // The stack has validated the section; an Error here is a warning, and the default stroke.
        const Result<MasterGeometry> master =
            configResult([&] { return MasterGeometry::fromJson(JsonReader(sim.config(), "").object("master")); });
        if (!master)
            emit warning(QString::fromStdString("the virtual master's stroke is 130 mm: " + master.error().message()));
        const double stroke = master ? master->handleStroke : 0.0;
        hand_ = new ui::VirtualMasterDock(stroke > 0 ? stroke : 0.130, &window_, &window_);
        window_.addSimulatorDock(hand_, Qt::LeftDockWidgetArea); // put back by View > Reset layout
    }
    hand_->setPose(Vec3::Zero(), stack_.initialHandlePosition());
    sim::VirtualOperator* op = &sim.simRig().virtualOperator(); // any thread; the loop never waits for it
    QObject::disconnect(handConnection_);
    ConsoleController* controller = stack_.controller();
    handConnection_ =
        connect(hand_, &ui::VirtualMasterDock::poseRequested, this, [op, controller](const Vec3& mu, double h) {
            op->setTargetPose(mu, h);
            controller->inputArrived(); // the master's move is shown at the input poll rate
        });
}

void ConsoleRuntime::connectDiagnostics()
{
    if (!diagnostics_) {
        auto* dock = new QDockWidget(tr("Diagnostics"), &window_);
        dock->setObjectName(QStringLiteral("diagnosticsDock"));
        diagnostics_ = new ui::DiagnosticsPanel(dock);
        dock->setWidget(diagnostics_);
        window_.addEngineerDock(dock, Qt::BottomDockWidgetArea);
    }
    diagnostics_->attach(rigStack());
    // Traces go beside the session files (the running session's folder), never the working directory.
    const SessionRecordingOptions& session = stack_.options().session;
    std::string traceFolder = session.directory.empty() ? SessionRecording::defaultDirectory() : session.directory;
    if (recording() && !recording()->path().empty())
        traceFolder = std::filesystem::absolute(recording()->path()).parent_path().string();
    diagnostics_->setTraceFolder(QString::fromStdString(traceFolder));
    ui::DiagnosticsPanel* panel = diagnostics_;
    ConsoleController* controller = stack_.controller();
    connect(controller, &ConsoleController::polled, panel,
            [panel, controller] { panel->update(controller->snapshot()); });
}

void ConsoleRuntime::attachPlanReview()
{
    PlanReview* review = stack_.planReview();
    if (!review) {
        if (planDock_) planDock_->hide();
        return;
    }
    if (!planDock_) {
        planDock_ = new QDockWidget(tr("Navigation plans"), &window_);
        planDock_->setObjectName(QStringLiteral("navigationPlansDock"));
        planPanel_ = new ui::PlanReviewPanel(planDock_);
        planDock_->setWidget(planPanel_);
        window_.addWindowDock(planDock_, QSize(720, 320));
    }
    connectPlanReview(*review, *planPanel_);
    QDockWidget* dock = planDock_;
    connect(review, &PlanReview::planArrived, dock, [dock] {
        dock->show();
        dock->raise();
    });
}

void ConsoleRuntime::stop()
{
    if (!stack_.active()) return;
    emit stopping();
    if (stack_.controller()) stack_.controller()->stop();
    if (diagnostics_) diagnostics_->attach(nullptr);
    QObject::disconnect(handConnection_);
    stack_.stop();
}

bool ConsoleRuntime::restart(const Json& config)
{
    if (std::string refusal = stack_.restartRefusal(); !refusal.empty()) {
        error_ = std::move(refusal);
        return false;
    }
    const Json previous = config_;
    if (start(config)) return true;
    // The new configuration did not come up: go back to the one that ran, keeping the reason.
    const std::string reason = error_;
    if (!previous.is_null() && start(previous))
        error_ = reason + " (the previous configuration is running again)";
    else
        error_ = reason;
    return false;
}

} // namespace ns::app
