#pragma once
// The engineer's calibration panel (a dock registered with MainWindow::addEngineerDock): the
// CalibrationModel's fields in tabs (master with a column per chain, slave and limits, control,
// CAN) with their units; edits staged and checked at once (the loaders' field and reason shown,
// nothing applied); "Review changes" lists field / old / new and asks for confirmation; on
// confirmation the model saves the file and the audit log and the panel applies the new
// configuration through ConsoleRuntime::restart (refused while engaged: the file stays saved
// and the panel applies it once the robot is Ready again, or the next start does).
// "Zero encoders at home" and "Tare force sensor" act on the running stack. It presents; the
// model and the control cycle decide.
#include "app/console/calibration_model.hpp"

#include <QDialog>
#include <QWidget>
#include <array>
#include <map>
#include <memory>

class QCheckBox;
class QComboBox;
class QLabel;
class QLineEdit;
class QPushButton;
class QTableWidget;
class QTabWidget;
class QVBoxLayout;

namespace ns::app {

class ConsoleRuntime;

/// The review list before a save: field, old, new; OK saves, Cancel keeps the edits staged.
class CalibrationReviewDialog : public QDialog {
    Q_OBJECT
public:
    /// `config`: the saved configuration, for the fields' names as the panel shows them.
    CalibrationReviewDialog(const std::vector<ConfigChange>& changes, const QString& configPath, const Json& config,
                            QWidget* parent = nullptr);
    QTableWidget* table() const { return table_; }

private:
    QTableWidget* table_ = nullptr;
};

class CalibrationPanel : public QWidget {
    Q_OBJECT
public:
    /// `who` names the engineer in the audit log (--operator NAME or $USER).
    CalibrationPanel(std::unique_ptr<CalibrationModel> model, std::string who, QWidget* parent = nullptr);
    ~CalibrationPanel() override;

    CalibrationModel& model() const { return *model_; }
    /// The running stack: zeroing reads its snapshot, tare goes through its controller, a save is
    /// applied with restart(). Null: saves only (applied at the next start).
    void setRuntime(ConsoleRuntime* runtime);
    /// How the review is confirmed: by default a CalibrationReviewDialog; tests replace it.
    void setConfirmer(std::function<bool(const std::vector<ConfigChange>&)> confirm);

    /// The field's editor: a line edit (numbers, text), a checkbox (booleans) or a combo box
    /// (+1/-1, a choice); editor() is the line edit or null. Each is named for the person
    /// (accessible name: displayFieldName), the JSON path in its description.
    QWidget* editorWidget(const std::string& field) const;
    QLineEdit* editor(const std::string& field) const;
    QCheckBox* checkBox(const std::string& field) const;
    QComboBox* comboBox(const std::string& field) const;
    QLabel* problemLabel() const { return problem_; }
    QLabel* statusLabel() const { return status_; }
    QLabel* forceLabel() const { return force_; }
    QPushButton* reviewButton() const { return review_; }
    QPushButton* discardButton() const { return discard_; }
    QPushButton* zeroButton() const { return zero_; }
    QPushButton* tareButton() const { return tare_; }
    QPushButton* applyButton() const { return apply_; }
    QTabWidget* tabs() const { return tabs_; }
    bool applyPending() const { return applyPending_; }

public slots:
    /// Stages the text typed into a field's editor (as the editor's editingFinished does).
    void stageFromEditor(const QString& field);
    /// Review, confirmation, save, audit, apply. False when nothing was saved.
    bool reviewAndSave();
    void discardChanges();
    /// Stages new encoder offsets from the master held at its home pose. False (reason in the
    /// status line) without a running stack or while engaged.
    bool zeroEncodersAtHome();
    void tareForceSensor();
    /// Applies the saved configuration now (restart); false with the reason in the status line.
    bool applySaved();

signals:
    /// After a save: the changes written to the file and the audit log.
    void saved(const std::vector<ns::ConfigChange>& changes);
    /// After the running stack restarted with the saved configuration.
    void applied();

private:
    /// The tabs' page layouts: Master, Slave & limits, Control, CAN.
    using Pages = std::array<QVBoxLayout*, 4>;
    void build();
    /// The fields' editors in their groups (a group box per group, a grid in it), page by page.
    void addFieldEditors(const Pages& pages);
    /// Zero encoders (Master page), tare and the force readout (Control page).
    void addRigActions(const Pages& pages);
    /// The problem line, review / discard / apply and the status line under the tabs.
    void addFooter(QVBoxLayout* layout);
    void refresh();
    void refreshActions(); ///< the rig actions' enabled state (from the loop's state)
    void onPolled();
    void connectController();
    void setStatus(const QString& text, bool error = false);
    QWidget* makeEditor(const CalibrationField& f);
    /// Shows a value in the field's editor without staging it.
    void showValue(const std::string& field, const Json& value);
    void showSavedValues();
    /// The person's name of a field, and a problem in the person's words.
    QString displayName(const std::string& field) const;
    QString problemText(const CalibrationProblem& p) const;

    std::unique_ptr<CalibrationModel> model_;
    std::string who_;
    ConsoleRuntime* runtime_ = nullptr;
    std::function<bool(const std::vector<ConfigChange>&)> confirm_;
    std::map<std::string, QWidget*> editors_;
    QTabWidget* tabs_ = nullptr;
    QLabel* path_ = nullptr;
    QLabel* problem_ = nullptr;
    QLabel* status_ = nullptr;
    QLabel* force_ = nullptr;
    QPushButton* review_ = nullptr;
    QPushButton* discard_ = nullptr;
    QPushButton* zero_ = nullptr;
    QPushButton* tare_ = nullptr;
    QPushButton* apply_ = nullptr;
    bool applyPending_ = false;
    bool applyQueued_ = false;
    bool autoApply_ = false;                   ///< the last apply was refused because the robot was engaged
    std::vector<ConfigChange> pendingChanges_; ///< saved, not yet running
    QMetaObject::Connection polledConnection_;
};

} // namespace ns::app
