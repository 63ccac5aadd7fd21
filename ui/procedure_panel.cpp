#include "ui/procedure_panel.hpp"

#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSignalBlocker>
#include <QVBoxLayout>
#include <algorithm>

namespace ns::ui {

namespace {

const QColor kCurrentBackground(255, 232, 150);
const QColor kCurrentText(40, 32, 0);
const QColor kDoneText(70, 130, 80);

} // namespace

QString ProcedurePanel::stepName(ProcedureStep step)
{
    switch (step) {
    case ProcedureStep::SetTargetAndEntry: return tr("Set the target");
    case ProcedureStep::Align: return tr("Align the needle with the target");
    case ProcedureStep::Insert: return tr("Insert");
    case ProcedureStep::Check: return tr("Check the position error");
    case ProcedureStep::Steer: return tr("Steer towards the target");
    case ProcedureStep::Retract: return tr("Retract");
    case ProcedureStep::Done: return tr("Done");
    case ProcedureStep::Count: break;
    }
    return tr("Unknown step");
}

ProcedurePanel::ProcedurePanel(QWidget* parent) : QWidget(parent)
{
    auto* layout = new QVBoxLayout(this);

    auto* stepsBox = new QGroupBox(tr("Steps"), this);
    auto* stepsLayout = new QVBoxLayout(stepsBox);
    steps_ = new QListWidget(stepsBox);
    steps_->setSelectionMode(QAbstractItemView::NoSelection);
    steps_->setFocusPolicy(Qt::NoFocus);
    for (int i = 0; i < kProcedureStepCount; ++i) {
        auto* item = new QListWidgetItem(steps_);
        item->setFlags(Qt::ItemIsEnabled);
        item->setText(stepName(static_cast<ProcedureStep>(i)));
    }
    const int listHeight = steps_->sizeHintForRow(0) * kProcedureStepCount + 2 * steps_->frameWidth() + 6;
    steps_->setMinimumHeight(listHeight);
    steps_->setMaximumHeight(listHeight);
    steps_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    steps_->setVerticalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    stepsLayout->addWidget(steps_);
    pass_ = new QLabel(stepsBox);
    stepsLayout->addWidget(pass_);
    layout->addWidget(stepsBox);

    auto* nowBox = new QGroupBox(tr("Now"), this);
    auto* nowLayout = new QVBoxLayout(nowBox);
    instruction_ = new QLabel(nowBox);
    instruction_->setWordWrap(true);
    QFont big = instruction_->font();
    big.setPointSizeF(big.pointSizeF() * 1.15);
    big.setBold(true);
    instruction_->setFont(big);
    measurement_ = new QLabel(nowBox);
    measurement_->setWordWrap(true);
    measurement_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    nowLayout->addWidget(instruction_);
    nowLayout->addWidget(measurement_);
    layout->addWidget(nowBox);

    auto* targetBox = new QGroupBox(tr("Target (mm, RCM frame)"), this);
    auto* targetLayout = new QGridLayout(targetBox);
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
        auto* spin = new QDoubleSpinBox(targetBox);
        spin->setRange(-150.0, 150.0);
        spin->setDecimals(1);
        spin->setSingleStep(0.5);
        spin->setPrefix(QStringLiteral("%1 ").arg(QLatin1String(axes[i])));
        spin->setAccessibleName(tr("Target %1 in millimetres").arg(QLatin1String(axes[i])));
        spin->setMinimumWidth(60);
        target_[i] = spin;
        targetLayout->addWidget(spin, 0, i);
        connect(spin, &QDoubleSpinBox::valueChanged, this, [this] { targetEdited_ = true; });
    }
    setTarget_ = new QPushButton(tr("Set target"), targetBox);
    targetLayout->addWidget(setTarget_, 1, 0, 1, 3);
    layout->addWidget(targetBox);

    auto* actions = new QGroupBox(tr("Operator"), this);
    auto* grid = new QGridLayout(actions);
    engage_ = new QPushButton(actions);
    clutch_ = new QPushButton(actions);
    lock_ = new QPushButton(actions);
    next_ = new QPushButton(actions);
    retract_ = new QPushButton(actions);
    for (QPushButton* b : {engage_, clutch_, lock_, next_, retract_})
        b->setMinimumHeight(34);
    grid->addWidget(engage_, 0, 0);
    grid->addWidget(clutch_, 1, 0);
    grid->addWidget(lock_, 2, 0);
    grid->addWidget(next_, 3, 0);
    grid->addWidget(retract_, 4, 0);
    layout->addWidget(actions);
    layout->addStretch(1);

    connect(engage_, &QPushButton::clicked, this, [this] { triggerEngage(); });
    connect(clutch_, &QPushButton::clicked, this, [this] { triggerClutch(); });
    connect(lock_, &QPushButton::clicked, this, [this] { triggerLockOrientation(); });
    connect(next_, &QPushButton::clicked, this, [this] { triggerNextStep(); });
    connect(retract_, &QPushButton::clicked, this, [this] { triggerRetract(); });
    connect(setTarget_, &QPushButton::clicked, this, [this] { requestTarget(); });

    setState(ProcedureViewState{});
}

void ProcedurePanel::setState(const ProcedureViewState& state)
{
    state_ = state;
    const int current = static_cast<int>(state.current);
    for (int i = 0; i < kProcedureStepCount; ++i) {
        QListWidgetItem* item = steps_->item(i);
        const bool isCurrent = i == current;
        const bool done = (state.completedSteps >> i) & 1u;
        const QString mark = isCurrent ? QStringLiteral("\u25B6 ")
                             : done    ? QStringLiteral("\u2713 ")
                                       : QStringLiteral("   ");
        item->setText(mark + stepName(static_cast<ProcedureStep>(i)));
        QFont f = steps_->font();
        f.setBold(isCurrent);
        item->setFont(f);
        item->setBackground(isCurrent ? QBrush(kCurrentBackground) : QBrush());
        item->setForeground(isCurrent ? QBrush(kCurrentText) : done ? QBrush(kDoneText) : QBrush());
        item->setData(Qt::UserRole, isCurrent);
        item->setData(Qt::AccessibleDescriptionRole, isCurrent ? tr("current step") : done ? tr("done") : QString());
    }
    steps_->scrollToItem(steps_->item(current));
    pass_->setText(state.insertionPass > 0 ? tr("Insertion pass %1").arg(state.insertionPass) : QString());
    pass_->setVisible(state.insertionPass > 0);

    instruction_->setText(QString::fromStdString(state.instruction));
    measurement_->setText(QString::fromStdString(state.measurement));
    measurement_->setVisible(!state.measurement.empty());

    engage_->setText(state.engaged ? tr("Disengage (Space)") : tr("Engage (Space)"));
    clutch_->setText(state.clutchActive ? tr("Release clutch (C)") : tr("Clutch (C)"));
    lock_->setText(state.orientationLocked ? tr("Unlock orientation (L)") : tr("Lock orientation (L)"));
    next_->setText(tr("Next step (N)"));
    retract_->setText(tr("Retract (R)"));
    engage_->setEnabled(enabled(kActionEngage));
    clutch_->setEnabled(enabled(kActionClutch));
    lock_->setEnabled(enabled(kActionLockOrientation));
    next_->setEnabled(enabled(kActionNextStep));
    retract_->setEnabled(enabled(kActionRetract));
    setTarget_->setEnabled(enabled(kActionSetTarget));

    // Show the current target unless the operator is typing a new one.
    const bool editing =
        targetEdited_ && std::any_of(target_.begin(), target_.end(), [](QDoubleSpinBox* s) { return s->hasFocus(); });
    if (!editing) {
        for (int i = 0; i < 3; ++i) {
            const QSignalBlocker block(target_[i]);
            target_[i]->setValue(state.target[i] * 1e3);
        }
        targetEdited_ = false;
    }
    for (QDoubleSpinBox* s : target_)
        s->setEnabled(enabled(kActionSetTarget));
}

bool ProcedurePanel::triggerEngage()
{
    if (!enabled(kActionEngage)) return false;
    emit engageRequested(!state_.engaged);
    return true;
}

bool ProcedurePanel::triggerClutch()
{
    if (!enabled(kActionClutch)) return false;
    emit clutchRequested(!state_.clutchActive);
    return true;
}

bool ProcedurePanel::triggerLockOrientation()
{
    if (!enabled(kActionLockOrientation)) return false;
    emit lockOrientationRequested(!state_.orientationLocked);
    return true;
}

bool ProcedurePanel::triggerNextStep()
{
    if (!enabled(kActionNextStep)) return false;
    emit nextStepRequested();
    return true;
}

bool ProcedurePanel::triggerRetract()
{
    if (!enabled(kActionRetract)) return false;
    emit retractRequested();
    return true;
}

void ProcedurePanel::requestTarget()
{
    if (!enabled(kActionSetTarget)) return;
    targetEdited_ = false;
    emit setTargetRequested(target_[0]->value() * 1e-3, target_[1]->value() * 1e-3, target_[2]->value() * 1e-3);
}

} // namespace ns::ui
