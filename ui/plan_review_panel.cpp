#include "ui/plan_review_panel.hpp"

#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <algorithm>

namespace ns::ui {

PlanReviewPanel::PlanReviewPanel(QWidget* parent) : QWidget(parent)
{
    auto* layout = new QVBoxLayout(this);
    auto* intro = new QLabel(tr("Plans sent by the navigation software. A plan is applied only when you apply it, "
                                "in step Set the target; it never moves the robot."),
                             this);
    intro->setWordWrap(true);
    layout->addWidget(intro);
    list_ = new QTreeWidget(this);
    list_->setAccessibleName(tr("Received plans"));
    list_->setColumnCount(4);
    list_->setHeaderLabels({tr("Sender"), tr("Type"), tr("Target (robot)"), tr("Check")});
    list_->setRootIsDecorated(false);
    list_->setWordWrap(true);
    list_->header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
    list_->header()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
    // The whole target, "(6.0, -4.0, -40.0) mm": the header's default width cut it to "(6.0, -4.0, ...".
    list_->header()->setSectionResizeMode(2, QHeaderView::ResizeToContents);
    layout->addWidget(list_, 1);
    note_ = new QLabel(this);
    note_->setAccessibleName(tr("Plan review note"));
    note_->setWordWrap(true);
    layout->addWidget(note_);
    apply_ = new QPushButton(tr("Apply plan"), this);
    apply_->setAccessibleName(tr("Apply plan"));
    reject_ = new QPushButton(tr("Reject plan"), this);
    reject_->setAccessibleName(tr("Reject plan"));
    auto* buttons = new QHBoxLayout;
    buttons->addWidget(apply_);
    buttons->addWidget(reject_);
    layout->addLayout(buttons);
    connect(apply_, &QPushButton::clicked, this, [this] {
        if (const std::uint64_t id = currentPlan()) emit applyRequested(id);
    });
    connect(reject_, &QPushButton::clicked, this, [this] {
        if (const std::uint64_t id = currentPlan()) emit rejectRequested(id);
    });
    setState({});
}

std::uint64_t PlanReviewPanel::currentPlan() const
{
    // A held row's id; refused rows (and "No plan waiting") carry 0 and cannot be selected (the keys
    // may still make one current: then it counts as no selection, the oldest held plan is meant).
    if (const QTreeWidgetItem* item = list_->currentItem())
        if (const std::uint64_t id = item->data(0, Qt::UserRole).toULongLong()) return id;
    for (int i = 0; i < list_->topLevelItemCount(); ++i)
        if (const std::uint64_t id = list_->topLevelItem(i)->data(0, Qt::UserRole).toULongLong()) return id;
    return 0;
}

void PlanReviewPanel::setState(const PlanReviewViewState& state)
{
    const std::uint64_t selected = list_->currentItem() ? list_->currentItem()->data(0, Qt::UserRole).toULongLong() : 0;
    state_ = state;
    list_->clear();
    const auto held =
        std::count_if(state.plans.begin(), state.plans.end(), [](const PlanRow& r) { return !r.refused; });
    if (held == 0) // across the row: in the Type column, sized to "TargetToRobot" below it, it was cut
        (new QTreeWidgetItem(list_, {tr("No plan waiting")}))->setFirstColumnSpanned(true);
    for (const PlanRow& r : state.plans) {
        auto* item = new QTreeWidgetItem(list_, {QString::fromStdString(r.sender), QString::fromStdString(r.type),
                                                 QString::fromStdString(r.target), QString::fromStdString(r.check)});
        if (r.refused) {
            item->setFlags(Qt::ItemIsEnabled); // shown with its reason, not selectable: it cannot be applied
            continue;
        }
        item->setData(0, Qt::UserRole, QVariant::fromValue<qulonglong>(r.id));
        if (r.id == selected) list_->setCurrentItem(item);
    }
    const bool any = held > 0;
    apply_->setEnabled(any && state.applyAllowed);
    reject_->setEnabled(any);
    note_->setText(QString::fromStdString(state.note));
    note_->setVisible(!state.note.empty());
}

} // namespace ns::ui
