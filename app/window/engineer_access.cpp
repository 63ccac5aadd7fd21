#include "app/window/engineer_access.hpp"

#include "app/window/calibration_panel.hpp"
#include "ui/main_window.hpp"

#include <QAction>
#include <QDockWidget>
#include <QLabel>
#include <QMenu>
#include <QStatusBar>

namespace ns::app {
namespace {

/// The configuration's engineer entry; none when it has none or an invalid one (the console
/// refuses that one at start, ConsoleApplication::loadConfiguration, with the field and reason).
std::optional<EngineerConfig> engineerEntryOf(const Json& config)
{
    Result<std::optional<EngineerConfig>> entry = EngineerConfig::fromRoot(config);
    return entry ? std::move(*entry) : std::nullopt;
}

} // namespace

EngineerAccess::EngineerAccess(ui::MainWindow& window, const Json& fileConfig, std::string configPath, std::string who,
                               QObject* parent)
    : QObject(parent), window_(window), login_(engineerEntryOf(fileConfig))
{
    QMenu* menu = window_.engineerMenu();
    loginAction_ = new QAction(tr("Log in as &engineer…"), this);
    loginAction_->setObjectName(QStringLiteral("engineerLogin"));
    logoutAction_ = new QAction(tr("Back to &clinician"), this);
    logoutAction_->setObjectName(QStringLiteral("engineerLogout"));
    const auto actions = menu->actions();
    QAction* first = actions.isEmpty() ? nullptr : actions.first();
    menu->insertAction(first, loginAction_);
    menu->insertAction(first, logoutAction_);
    menu->insertSeparator(first);
    connect(loginAction_, &QAction::triggered, this, [this] { logIn(); });
    connect(logoutAction_, &QAction::triggered, this, &EngineerAccess::backToClinician);

    note_ = new QLabel(&window_);
    note_->setObjectName(QStringLiteral("roleNote"));
    window_.statusBar()->addWidget(note_);
    note_->hide();

    panel_ =
        new CalibrationPanel(std::make_unique<CalibrationModel>(fileConfig, std::move(configPath)), std::move(who));
    dock_ = new QDockWidget(tr("Calibration"), &window_);
    dock_->setObjectName(QStringLiteral("calibrationDock"));
    dock_->setWidget(panel_);
    window_.addEngineerDock(dock_, Qt::RightDockWidgetArea);
    updateActions();
}

void EngineerAccess::setRuntime(ConsoleRuntime* runtime)
{
    panel_->setRuntime(runtime);
}

bool EngineerAccess::logIn(const std::optional<std::string>& presetPin)
{
    if (window_.role() == ui::ConsoleRole::Engineer) return true;
    std::string reason;
    bool ok = false;
    if (presetPin) {
        const ui::EngineerLogin::Result r = login_.tryPin(*presetPin);
        ok = r == ui::EngineerLogin::Result::Accepted;
        if (r == ui::EngineerLogin::Result::Refused)
            reason = "the engineer PIN given to the console was refused (" + std::to_string(login_.attemptsLeft()) +
                     " attempts left from Engineer > Log in as engineer)";
        else if (!ok)
            reason = login_.message(r);
    } else {
        ok = ui::askEngineerPin(&window_, login_, reason);
    }
    if (!ok) {
        if (!reason.empty()) setNote("Clinician role: " + reason, true);
        updateActions();
        return false;
    }
    window_.setRole(ui::ConsoleRole::Engineer);
    setNote("Engineer role", false);
    // The panel needs room: first shown as a tab beside the procedure panel (the engineer does
    // not run a procedure), wide enough for the four chain columns.
    if (!placed_ && !dock_->isFloating()) {
        window_.tabifyDockWidget(window_.procedureDock(), dock_);
        window_.resizeDocks({dock_}, {470}, Qt::Horizontal);
        placed_ = true;
    }
    dock_->show();
    dock_->raise();
    updateActions();
    emit roleChanged(true);
    return true;
}

void EngineerAccess::backToClinician()
{
    window_.setRole(ui::ConsoleRole::Clinician);
    setNote("", false);
    updateActions();
    emit roleChanged(false);
}

void EngineerAccess::setNote(const std::string& text, bool warning)
{
    noteText_ = text;
    note_->setText(QString::fromStdString(text));
    note_->setStyleSheet(warning ? QStringLiteral("QLabel { color: #b00020; font-weight: bold; }")
                                 : QStringLiteral("QLabel { color: #1f5fa8; font-weight: bold; }"));
    note_->setVisible(!text.empty());
}

void EngineerAccess::updateActions()
{
    const bool engineer = window_.role() == ui::ConsoleRole::Engineer;
    loginAction_->setEnabled(!engineer && login_.available() && !login_.locked());
    logoutAction_->setEnabled(engineer);
    if (!login_.available())
        loginAction_->setToolTip(QString::fromStdString(login_.message(ui::EngineerLogin::Result::NoEngineerEntry)));
}

} // namespace ns::app
