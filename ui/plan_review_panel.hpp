#pragma once
// The plans received from the navigation software (OpenIGTLink) and held for the clinician: one
// row per plan (sender, type, target in the robot frame, the workspace check) and the buttons
// "Apply plan" / "Reject plan" for the selected row (the oldest when none is selected). Presents
// a PlanReviewViewState; the buttons only emit requests (app/console/plan_review decides).
#include "ui/plan_review_state.hpp"

#include <QWidget>

class QLabel;
class QPushButton;
class QTreeWidget;

namespace ns::ui {

class PlanReviewPanel : public QWidget {
    Q_OBJECT
public:
    explicit PlanReviewPanel(QWidget* parent = nullptr);

    void setState(const PlanReviewViewState& state);
    const PlanReviewViewState& state() const { return state_; }
    /// The plan the buttons act on: the selected row's, else the oldest; 0 when none is held.
    std::uint64_t currentPlan() const;

    QTreeWidget* planList() const { return list_; }
    QPushButton* applyButton() const { return apply_; }
    QPushButton* rejectButton() const { return reject_; }
    QLabel* noteLabel() const { return note_; }

signals:
    void applyRequested(quint64 id);
    void rejectRequested(quint64 id);

private:
    PlanReviewViewState state_;
    QTreeWidget* list_ = nullptr;
    QPushButton* apply_ = nullptr;
    QPushButton* reject_ = nullptr;
    QLabel* note_ = nullptr;
};

} // namespace ns::ui
