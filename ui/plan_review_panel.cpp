#include "ui/plan_review_panel.hpp"

#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QPushButton>
#include <QTreeWidget>
#include <QVBoxLayout>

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
    const QTreeWidgetItem* item = list_->currentItem();
    if (!item && list_->topLevelItemCount() > 0) item = list_->topLevelItem(0);
    return item ? item->data(0, Qt::UserRole).toULongLong() : 0;
}

void PlanReviewPanel::setState(const PlanReviewViewState& state)
{
    const std::uint64_t selected = list_->currentItem() ? currentPlan() : 0;
    state_ = state;
    list_->clear();
    for (const PlanRow& r : state.plans) {
        auto* item = new QTreeWidgetItem(list_, {QString::fromStdString(r.sender), QString::fromStdString(r.type),
                                                 QString::fromStdString(r.target), QString::fromStdString(r.check)});
        item->setData(0, Qt::UserRole, QVariant::fromValue<qulonglong>(r.id));
        if (r.id == selected) list_->setCurrentItem(item);
    }
    if (state.plans.empty()) new QTreeWidgetItem(list_, {QString(), tr("No plan waiting"), QString(), QString()});
    const bool any = !state.plans.empty();
    apply_->setEnabled(any && state.applyAllowed);
    reject_->setEnabled(any);
    note_->setText(QString::fromStdString(state.note));
    note_->setVisible(!state.note.empty());
}

} // namespace ns::ui
