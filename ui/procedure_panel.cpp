#include "ui/procedure_panel.hpp"

#include <QDoubleSpinBox>
#include <QFormLayout>
#include <QGridLayout>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QSignalBlocker>
#include <QVBoxLayout>
#include <QWheelEvent>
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

namespace {

/// A target box that the mouse wheel changes only while it has the keyboard focus: scrolling the
/// dock over it must not silently change the plan (the wheel goes on to the scroll area).
class FocusedWheelSpinBox : public QDoubleSpinBox {
public:
    using QDoubleSpinBox::QDoubleSpinBox;

protected:
    void wheelEvent(QWheelEvent* event) override
    {
        if (hasFocus()) {
            QDoubleSpinBox::wheelEvent(event);
        } else {
            event->ignore();
        }
    }
};

QLabel* wrappedLabel(QWidget* parent, const QString& accessibleName)
{
    auto* label = new QLabel(parent);
    label->setWordWrap(true);
    label->setAccessibleName(accessibleName);
    label->setTextInteractionFlags(Qt::TextSelectableByMouse);
    return label;
}

} // namespace

ProcedurePanel::ProcedurePanel(QWidget* parent) : QWidget(parent)
{
    auto* layout = new QVBoxLayout(this);
    layout->setContentsMargins(4, 4, 4, 4);
    layout->setSpacing(4);

    auto* stepsBox = new QGroupBox(tr("Steps"), this);
    auto* stepsLayout = new QVBoxLayout(stepsBox);
    stepsLayout->setContentsMargins(4, 2, 4, 2);
    steps_ = new QListWidget(stepsBox);
    steps_->setAccessibleName(tr("Procedure steps"));
    steps_->setSelectionMode(QAbstractItemView::NoSelection);
    steps_->setFocusPolicy(Qt::NoFocus);
    for (int i = 0; i < kProcedureStepCount; ++i) {
        auto* item = new QListWidgetItem(steps_);
        item->setFlags(Qt::ItemIsEnabled);
        item->setText(stepName(static_cast<ProcedureStep>(i)));
    }
    const int listHeight = steps_->sizeHintForRow(0) * kProcedureStepCount + 2 * steps_->frameWidth() + 2;
    steps_->setMinimumHeight(listHeight);
    steps_->setMaximumHeight(listHeight);
    steps_->setHorizontalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    steps_->setVerticalScrollBarPolicy(Qt::ScrollBarAlwaysOff);
    stepsLayout->addWidget(steps_);
    pass_ = new QLabel(stepsBox);
    stepsLayout->addWidget(pass_);
    layout->addWidget(stepsBox);
    layout->addWidget(buildNowBox());
    layout->addWidget(buildActionBox());
    layout->addWidget(buildTargetBox());
    layout->addStretch(1);

    setState(ProcedureViewState{});
}

QWidget* ProcedurePanel::buildNowBox()
{
    auto* nowBox = new QGroupBox(tr("Now"), this);
    auto* nowLayout = new QVBoxLayout(nowBox);
    nowLayout->setContentsMargins(4, 2, 4, 2);
    nowLayout->setSpacing(3);
    instruction_ = wrappedLabel(nowBox, tr("Instruction"));
    QFont big = instruction_->font();
    big.setPointSizeF(big.pointSizeF() * 1.1);
    big.setBold(true);
    instruction_->setFont(big);
    measurement_ = wrappedLabel(nowBox, tr("Measurement"));
    liveMeasurement_ = std::make_unique<LiveText>(measurement_);
    tolerances_ = wrappedLabel(nowBox, tr("Tolerances"));
    tolerances_->setStyleSheet(QStringLiteral("color: #50565f;"));
    clearance_ = wrappedLabel(nowBox, tr("Vessel clearance"));
    clearanceAlert_ = wrappedLabel(nowBox, tr("Vessel clearance warning"));
    notice_ = wrappedLabel(nowBox, tr("Notice"));
    notice_->setStyleSheet(QStringLiteral("QLabel { background-color: #fff1c2; color: #3a2c00; border: 1px solid "
                                          "#d9a400; border-radius: 3px; padding: 3px; }"));
    // The way back from a stop, where the person is looking.
    stopRow_ = new QWidget(nowBox);
    auto* stopLayout = new QHBoxLayout(stopRow_);
    stopLayout->setContentsMargins(0, 0, 0, 0);
    release_ = new QPushButton(tr("Release emergency stop"), stopRow_);
    release_->setAccessibleName(tr("Release emergency stop"));
    rearm_ = new QPushButton(tr("Re-arm"), stopRow_);
    rearm_->setAccessibleName(tr("Re-arm"));
    for (QPushButton* b : {release_, rearm_}) {
        b->setMinimumHeight(30);
        stopLayout->addWidget(b);
    }
    connect(release_, &QPushButton::clicked, this, [this] { triggerReleaseStop(); });
    connect(rearm_, &QPushButton::clicked, this, [this] { triggerRearm(); });
    for (QWidget* w : {static_cast<QWidget*>(instruction_), static_cast<QWidget*>(measurement_),
                       static_cast<QWidget*>(tolerances_), static_cast<QWidget*>(clearance_),
                       static_cast<QWidget*>(clearanceAlert_), static_cast<QWidget*>(notice_), stopRow_})
        nowLayout->addWidget(w);
    return nowBox;
}

QWidget* ProcedurePanel::buildTargetBox()
{
    auto* targetBox = new QGroupBox(tr("Target (mm, RCM frame)"), this);
    auto* targetLayout = new QGridLayout(targetBox);
    targetLayout->setContentsMargins(4, 2, 4, 2);
    const char* axes[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
        auto* spin = new FocusedWheelSpinBox(targetBox);
        spin->setFocusPolicy(Qt::StrongFocus); // not WheelFocus: the wheel does not take the focus
        spin->setRange(-150.0, 150.0);
        spin->setDecimals(1);
        spin->setSingleStep(0.5);
        spin->setPrefix(QStringLiteral("%1 ").arg(QLatin1String(axes[i])));
        spin->setAccessibleName(tr("Target %1 in millimetres").arg(QLatin1String(axes[i])));
        spin->setMinimumWidth(56);
        target_[i] = spin;
        targetLayout->addWidget(spin, 0, i);
    }
    setTarget_ = new QPushButton(tr("Set target"), targetBox);
    setTarget_->setAccessibleName(tr("Set target"));
    targetLayout->addWidget(setTarget_, 0, 3); // one row: the panel fits 1024x640 without scrolling
    connect(setTarget_, &QPushButton::clicked, this, [this] { requestTarget(); });
    return targetBox;
}

QWidget* ProcedurePanel::buildActionBox()
{
    auto* actions = new QGroupBox(tr("Operator"), this);
    auto* grid = new QGridLayout(actions);
    grid->setContentsMargins(4, 2, 4, 2);
    grid->setSpacing(4);
    engage_ = new QPushButton(actions);
    clutch_ = new QPushButton(actions);
    lock_ = new QPushButton(actions);
    next_ = new QPushButton(actions);
    retract_ = new QPushButton(actions);
    for (QPushButton* b : {engage_, clutch_, lock_, next_, retract_})
        b->setMinimumHeight(30);
    grid->addWidget(engage_, 0, 0);
    grid->addWidget(clutch_, 0, 1);
    grid->addWidget(lock_, 1, 0);
    grid->addWidget(next_, 1, 1);
    grid->addWidget(retract_, 2, 0, 1, 2);
    connect(engage_, &QPushButton::clicked, this, [this] { triggerEngage(); });
    connect(clutch_, &QPushButton::clicked, this, [this] { triggerClutch(); });
    connect(lock_, &QPushButton::clicked, this, [this] { triggerLockOrientation(); });
    connect(next_, &QPushButton::clicked, this, [this] { triggerNextStep(); });
    connect(retract_, &QPushButton::clicked, this, [this] { triggerRetract(); });
    return actions;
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
        const QString text = mark + stepName(static_cast<ProcedureStep>(i));
        if (item->text() != text) item->setText(text);
        QFont f = steps_->font();
        f.setBold(isCurrent);
        item->setFont(f);
        item->setBackground(isCurrent ? QBrush(kCurrentBackground) : QBrush());
        item->setForeground(isCurrent ? QBrush(kCurrentText) : done ? QBrush(kDoneText) : QBrush());
        item->setData(Qt::UserRole, isCurrent);
        item->setData(Qt::AccessibleDescriptionRole, isCurrent ? tr("current step") : done ? tr("done") : QString());
    }
    pass_->setText(state.insertionPass > 0 ? tr("Insertion pass %1").arg(state.insertionPass) : QString());
    pass_->setVisible(state.insertionPass > 0);

    const auto setText = [](QLabel* label, const std::string& text) {
        const QString t = QString::fromStdString(text);
        if (label->text() != t) label->setText(t);
        label->setVisible(!text.empty());
    };
    setText(instruction_, state.instruction);
    liveMeasurement_->set(QString::fromStdString(state.measurement));
    measurement_->setVisible(!state.measurement.empty());
    setText(tolerances_, state.tolerances);
    setText(notice_, state.notice);
    setText(clearance_, state.clearance);
    setText(clearanceAlert_, state.clearanceAlert);
    const QString alertStyle = state.needleHeld ? QStringLiteral("QLabel { background-color: #f8d7da; color: #58151c; "
                                                                 "border: 1px solid #b02a37; padding: 3px; }")
                                                : QStringLiteral("QLabel { background-color: #fff1c2; color: #3a2c00; "
                                                                 "border: 1px solid #d9a400; padding: 3px; }");
    if (clearanceAlert_->styleSheet() != alertStyle) clearanceAlert_->setStyleSheet(alertStyle);
    // The way back: from a stop, or from a needle hold once the shaft is clear (re-arm offered).
    stopRow_->setVisible(state.stopped || (state.needleHeld && enabled(kActionRearm)));
    release_->setVisible(state.stopped);
    release_->setEnabled(enabled(kActionReleaseStop));
    rearm_->setEnabled(enabled(kActionRearm));

    const auto label = [](QPushButton* b, const QString& name, const QString& key) {
        const QString text = QStringLiteral("%1 (%2)").arg(name, key);
        if (b->text() != text) b->setText(text);
        b->setAccessibleName(name);
    };
    label(engage_, state.engaged ? tr("Disengage") : tr("Engage"), tr("Space"));
    label(clutch_, state.clutchActive ? tr("Release clutch") : tr("Clutch"), QStringLiteral("C"));
    label(lock_, state.orientationLocked ? tr("Unlock orientation") : tr("Lock orientation"), QStringLiteral("L"));
    label(next_, tr("Next step"), QStringLiteral("N"));
    label(retract_, tr("Retract"), QStringLiteral("R"));
    engage_->setEnabled(enabled(kActionEngage));
    clutch_->setEnabled(enabled(kActionClutch));
    lock_->setEnabled(enabled(kActionLockOrientation));
    next_->setEnabled(enabled(kActionNextStep));
    retract_->setEnabled(enabled(kActionRetract));
    setTarget_->setEnabled(enabled(kActionSetTarget));
    showTarget(state.target);
    for (QDoubleSpinBox* s : target_)
        s->setEnabled(enabled(kActionSetTarget));
}

void ProcedurePanel::showTarget(const Vec3& target)
{
    // The boxes show the core's target when it changes; what the operator typed stays otherwise
    // (a refused Set target, a new plan started: the typed values are not overwritten).
    if (targetShown_ && target.cwiseEqual(shownTarget_).all()) return;
    for (int i = 0; i < 3; ++i) {
        const QSignalBlocker block(target_[i]);
        target_[i]->setValue(target[i] * 1e3);
    }
    shownTarget_ = target;
    targetShown_ = true;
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

bool ProcedurePanel::triggerReleaseStop()
{
    if (!enabled(kActionReleaseStop)) return false;
    emit releaseStopRequested();
    return true;
}

bool ProcedurePanel::triggerRearm()
{
    if (!enabled(kActionRearm)) return false;
    emit rearmRequested();
    return true;
}

void ProcedurePanel::requestTarget()
{
    if (!enabled(kActionSetTarget)) return;
    emit setTargetRequested(target_[0]->value() * 1e-3, target_[1]->value() * 1e-3, target_[2]->value() * 1e-3);
}

} // namespace ns::ui
