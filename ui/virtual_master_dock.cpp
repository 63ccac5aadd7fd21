#include "ui/virtual_master_dock.hpp"

#include <QFormLayout>
#include <QHBoxLayout>
#include <QKeySequence>
#include <QLabel>
#include <QShortcut>
#include <QSlider>
#include <cmath>

namespace ns::ui {

namespace {
constexpr int kAngleTicksPerDeg = 10; // 0.1 deg
constexpr int kHandleTicksPerMm = 10; // 0.1 mm
} // namespace

VirtualMasterDock::VirtualMasterDock(double handleStroke, QWidget* shortcutWindow, QWidget* parent)
    : QDockWidget(tr("Virtual master (simulated rig)"), parent)
{
    setObjectName(QStringLiteral("virtualMasterDock"));
    auto* body = new QWidget(this);
    auto* form = new QFormLayout(body);
    const char* names[3] = {"Tilt x (deg)", "Tilt y (deg)", "Roll z (deg)"};
    // Accessible names (screen readers, tests/person): the form's row label alone says "Tilt x".
    const char* spoken[3] = {"Master tilt x (deg)", "Master tilt y (deg)", "Master roll z (deg)"};
    const auto row = [&](QSlider*& slider, QLabel*& label, int lo, int hi, const QString& name,
                         const QString& accessible) {
        slider = new QSlider(Qt::Horizontal, body);
        slider->setAccessibleName(accessible);
        slider->setRange(lo, hi);
        slider->setFocusPolicy(Qt::ClickFocus); // the arrow keys stay the window's shortcuts
        label = new QLabel(body);
        label->setAccessibleName(tr("%1 value").arg(accessible));
        label->setMinimumWidth(56);
        auto* line = new QHBoxLayout;
        line->addWidget(slider, 1);
        line->addWidget(label);
        form->addRow(name, line);
        connect(slider, &QSlider::valueChanged, this, &VirtualMasterDock::changed);
    };
    const int a = static_cast<int>(kAngleRangeDeg * kAngleTicksPerDeg);
    for (int i = 0; i < 3; ++i)
        row(angle_[i], angleLabel_[i], -a, a, tr(names[i]), tr(spoken[i]));
    row(handle_, handleLabel_, 0, static_cast<int>(std::lround(handleStroke * 1e3 * kHandleTicksPerMm)),
        tr("Handle (mm)"), tr("Handle (mm)"));
    // Explicit lines, no word wrap: a wrapped label's minimum height is one line, so a short
    // window (800 px) squeezed the dock and clipped the hint. Unwrapped, the layout's minimum
    // covers every line and the dock keeps room for them.
    hint_ = new QLabel(tr("Arrows: tilt    Shift+arrows: roll\nPgUp/PgDn: handle"), body);
    hint_->setObjectName(QStringLiteral("keyHint"));
    hint_->setWordWrap(false);
    hint_->setSizePolicy(QSizePolicy::Preferred, QSizePolicy::Fixed);
    form->addRow(hint_);
    setWidget(body);

    if (shortcutWindow) {
        const auto key = [&](QKeySequence seq, auto fn) {
            auto* s = new QShortcut(seq, shortcutWindow);
            s->setContext(Qt::WindowShortcut);
            connect(s, &QShortcut::activated, this, fn);
        };
        key(QKeySequence(Qt::Key_Up), [this] { nudgeAngle(0, -kAngleKeyStepDeg); });
        key(QKeySequence(Qt::Key_Down), [this] { nudgeAngle(0, kAngleKeyStepDeg); });
        key(QKeySequence(Qt::Key_Left), [this] { nudgeAngle(1, -kAngleKeyStepDeg); });
        key(QKeySequence(Qt::Key_Right), [this] { nudgeAngle(1, kAngleKeyStepDeg); });
        key(QKeySequence(Qt::SHIFT | Qt::Key_Left), [this] { nudgeAngle(2, -kAngleKeyStepDeg); });
        key(QKeySequence(Qt::SHIFT | Qt::Key_Right), [this] { nudgeAngle(2, kAngleKeyStepDeg); });
        key(QKeySequence(Qt::Key_PageUp), [this] { nudgeHandle(kHandleKeyStepMm); });
        key(QKeySequence(Qt::Key_PageDown), [this] { nudgeHandle(-kHandleKeyStepMm); });
    }
    quiet_ = true;
    changed(); // labels
    quiet_ = false;
}

Vec3 VirtualMasterDock::mu() const
{
    Vec3 m;
    for (int i = 0; i < 3; ++i)
        m[i] = deg2rad(static_cast<double>(angle_[i]->value()) / kAngleTicksPerDeg);
    return m;
}

double VirtualMasterDock::handle() const
{
    return static_cast<double>(handle_->value()) / kHandleTicksPerMm * 1e-3;
}

void VirtualMasterDock::setPose(const Vec3& mu, double handle)
{
    quiet_ = true;
    for (int i = 0; i < 3; ++i)
        angle_[i]->setValue(static_cast<int>(std::lround(rad2deg(mu[i]) * kAngleTicksPerDeg)));
    handle_->setValue(static_cast<int>(std::lround(handle * 1e3 * kHandleTicksPerMm)));
    quiet_ = false;
    changed();
}

void VirtualMasterDock::nudgeAngle(int axis, double deg)
{
    if (axis < 0 || axis > 2) return;
    angle_[axis]->setValue(angle_[axis]->value() + static_cast<int>(std::lround(deg * kAngleTicksPerDeg)));
}

void VirtualMasterDock::nudgeHandle(double mm)
{
    handle_->setValue(handle_->value() + static_cast<int>(std::lround(mm * kHandleTicksPerMm)));
}

void VirtualMasterDock::changed()
{
    for (int i = 0; i < 3; ++i)
        angleLabel_[i]->setText(QString::number(static_cast<double>(angle_[i]->value()) / kAngleTicksPerDeg, 'f', 1));
    handleLabel_->setText(QString::number(static_cast<double>(handle_->value()) / kHandleTicksPerMm, 'f', 1));
    if (!quiet_) emit poseRequested(mu(), handle());
}

} // namespace ns::ui
