#pragma once
// The procedure panel: the steps of the paper's procedure (set target, align, insert, check,
// steer, retract, done) with the current one highlighted, the instruction and the last
// measurement, a target editor and the operator's buttons. It presents a ProcedureViewState and
// emits requests; whether a request is accepted is the core's decision (shown back as state).
#include "ui/live_text.hpp"
#include "ui/view_state.hpp"

#include <QWidget>
#include <array>
#include <memory>

class QDoubleSpinBox;
class QLabel;
class QListWidget;
class QPushButton;

namespace ns::ui {

class ProcedurePanel : public QWidget {
    Q_OBJECT
public:
    explicit ProcedurePanel(QWidget* parent = nullptr);

    void setState(const ProcedureViewState& state);
    const ProcedureViewState& state() const { return state_; }

    /// Translated name of a step, as listed.
    static QString stepName(ProcedureStep step);

    /// Emit the request of a button if the state enables it (used by keyboard shortcuts);
    /// return whether it was emitted.
    bool triggerEngage();
    bool triggerClutch();
    bool triggerLockOrientation();
    bool triggerNextStep();
    bool triggerRetract();
    bool triggerReleaseStop();
    bool triggerRearm();

    // For tests: the widgets.
    QListWidget* stepList() const { return steps_; }
    QPushButton* engageButton() const { return engage_; }
    QPushButton* clutchButton() const { return clutch_; }
    QPushButton* lockButton() const { return lock_; }
    QPushButton* nextButton() const { return next_; }
    QPushButton* retractButton() const { return retract_; }
    QPushButton* setTargetButton() const { return setTarget_; }
    QLabel* instructionLabel() const { return instruction_; }
    QLabel* measurementLabel() const { return measurement_; }
    QLabel* toleranceLabel() const { return tolerances_; }
    QLabel* noticeLabel() const { return notice_; }
    QLabel* clearanceLabel() const { return clearance_; }
    QLabel* clearanceAlertLabel() const { return clearanceAlert_; }
    QPushButton* releaseStopButton() const { return release_; }
    QPushButton* rearmButton() const { return rearm_; }
    std::array<QDoubleSpinBox*, 3> targetEditors() const { return target_; }

signals:
    void engageRequested(bool engage);
    void clutchRequested(bool clutch);
    void lockOrientationRequested(bool lock);
    void nextStepRequested();
    void retractRequested();
    void releaseStopRequested();
    void rearmRequested();
    /// The target (m, base frame) typed in the editor.
    void setTargetRequested(double x, double y, double z);

private:
    bool enabled(ProcedureAction a) const { return (state_.enabledActions & a) != 0; }
    void requestTarget();
    QWidget* buildNowBox();
    QWidget* buildTargetBox();
    QWidget* buildActionBox();
    void showTarget(const Vec3& target);

    ProcedureViewState state_;
    QListWidget* steps_ = nullptr;
    QLabel* pass_ = nullptr;
    QLabel* instruction_ = nullptr;
    QLabel* measurement_ = nullptr;
    std::unique_ptr<LiveText> liveMeasurement_; ///< the depth and errors: live figures
    QLabel* tolerances_ = nullptr;
    QLabel* notice_ = nullptr;
    QLabel* clearance_ = nullptr;
    QLabel* clearanceAlert_ = nullptr;
    QWidget* stopRow_ = nullptr;
    QPushButton* release_ = nullptr;
    QPushButton* rearm_ = nullptr;
    Vec3 shownTarget_{0.0, 0.0, 0.0};
    bool targetShown_ = false;
    std::array<QDoubleSpinBox*, 3> target_{};
    QPushButton* setTarget_ = nullptr;
    QPushButton* engage_ = nullptr;
    QPushButton* clutch_ = nullptr;
    QPushButton* lock_ = nullptr;
    QPushButton* next_ = nullptr;
    QPushButton* retract_ = nullptr;
};

} // namespace ns::ui
