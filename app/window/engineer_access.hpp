#pragma once
// The console's roles at run time: the Engineer menu's "Log in as engineer…" / "Back to
// clinician", the PIN check (EngineerLogin; a PinDialog, or a PIN given for tests and
// screenshots), a visible note in the status bar when the engineer role was refused, and the
// engineer docks it owns (the calibration panel), registered with MainWindow::addEngineerDock
// so a clinician can never open them.
#include "ui/engineer_pin.hpp"

#include <QObject>
#include <optional>
#include <string>

class QAction;
class QDockWidget;
class QLabel;

namespace ns::ui {
class MainWindow;
} // namespace ns::ui

namespace ns::app {

class CalibrationPanel;
class ConsoleRuntime;

class EngineerAccess : public QObject {
    Q_OBJECT
public:
    /// `fileConfig`: the configuration as read from `configPath` (the file the calibration
    /// saves into); its "engineer" entry holds the PIN hash (an invalid one, which the console
    /// refuses at start, cannot be entered here). `who` names the engineer in the audit log.
    EngineerAccess(ui::MainWindow& window, const Json& fileConfig, std::string configPath, std::string who,
                   QObject* parent = nullptr);

    /// Asks for the PIN (the dialog, or `presetPin` once when given) and on success gives the
    /// window the engineer role and shows the calibration dock. False with the reason in note().
    bool logIn(const std::optional<std::string>& presetPin = std::nullopt);
    void backToClinician();

    void setRuntime(ConsoleRuntime* runtime);
    ui::EngineerLogin& login() { return login_; }
    CalibrationPanel* calibrationPanel() const { return panel_; }
    QDockWidget* calibrationDock() const { return dock_; }
    QAction* loginAction() const { return loginAction_; }
    QAction* logoutAction() const { return logoutAction_; }
    QLabel* noteLabel() const { return note_; }
    const std::string& note() const { return noteText_; }

signals:
    void roleChanged(bool engineer);

private:
    void setNote(const std::string& text, bool warning);
    void updateActions();

    ui::MainWindow& window_;
    ui::EngineerLogin login_;
    CalibrationPanel* panel_ = nullptr;
    QDockWidget* dock_ = nullptr;
    QAction* loginAction_ = nullptr;
    QAction* logoutAction_ = nullptr;
    QLabel* note_ = nullptr;
    std::string noteText_;
    bool placed_ = false;
};

} // namespace ns::app
