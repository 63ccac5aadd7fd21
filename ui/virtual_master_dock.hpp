#pragma once
// The simulated rig's "hand": a dock with sliders for the master's three x-y-z Euler angles
// (deg) and the handle (mm), and keyboard shortcuts on the window (arrow keys tilt about x/y,
// Shift+arrows about z, PgUp/PgDn move the handle). Every change emits poseRequested in SI
// units; the console feeds it to the simulated master's virtual operator. Simulated rig only.
#include "core/kinematics/rotations.hpp"

#include <QDockWidget>

class QSlider;
class QLabel;

namespace ns::ui {

class VirtualMasterDock : public QDockWidget {
    Q_OBJECT
public:
    static constexpr double kAngleRangeDeg = 40.0;
    static constexpr double kAngleKeyStepDeg = 0.5;
    static constexpr double kHandleKeyStepMm = 1.0;

    /// handleStroke: m. The keyboard shortcuts are installed on `shortcutWindow` (if given).
    VirtualMasterDock(double handleStroke, QWidget* shortcutWindow, QWidget* parent = nullptr);

    Vec3 mu() const;       ///< rad
    double handle() const; ///< m
    /// Moves the sliders (and emits poseRequested once).
    void setPose(const Vec3& mu, double handle);
    QSlider* angleSlider(int axis) const { return angle_[axis]; }
    QSlider* handleSlider() const { return handle_; }
    /// The keyboard hint under the sliders.
    QLabel* keyHint() const { return hint_; }

public slots:
    void nudgeAngle(int axis, double deg);
    void nudgeHandle(double mm);

signals:
    void poseRequested(const ns::Vec3& mu, double handle);

private:
    void changed();

    QSlider* angle_[3] = {};
    QLabel* angleLabel_[3] = {};
    QSlider* handle_ = nullptr;
    QLabel* handleLabel_ = nullptr;
    QLabel* hint_ = nullptr;
    bool quiet_ = false;
};

} // namespace ns::ui
