#include "app/window/scripted_operator.hpp"

#include "app/console/console_controller.hpp"
#include "app/window/console_runtime.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QElapsedTimer>
#include <QTimer>
#include <memory>

namespace ns::ui {

void startScriptedOperator(ConsoleRuntime& runtime, const Json& config, QTimer& scriptTimer, QObject* context)
{
    if (!runtime.running() || !runtime.simStack()) return;
    const Json& c = config["phantom"]["target"]["centre_mm"];
    const Vec3 target(c[0].get<double>() * 1e-3, c[1].get<double>() * 1e-3, c[2].get<double>() * 1e-3);
    // The master pose whose image points the needle at the target (cmd_scenario's Operator::aim).
    const Vec3 axis = -target.normalized();
    Mat3 r = Mat3::Identity();
    const Vec3 k = Vec3::UnitZ().cross(axis);
    if (k.norm() > 1e-12) r = Eigen::AngleAxisd(std::asin(std::min(1.0, k.norm())), k.normalized()).toRotationMatrix();
    const Vec3 aim = eulerXyzFromMatrix(runtime.simStack()->cycle().teleoperation().masterImageOf(r));
    struct State {
        int phase = 0;
        double phaseStart = 0;
        double last = 0;
        QElapsedTimer scriptClock;
    };
    auto st = std::make_shared<State>();
    st->scriptClock.start();
    QObject::connect(&scriptTimer, &QTimer::timeout, context, [&runtime, st, target, aim] {
        ConsoleController* controller = runtime.controller();
        VirtualMasterDock* hand = runtime.virtualMaster();
        if (!controller || !hand) return;
        const double t = st->scriptClock.nsecsElapsed() * 1e-9;
        const double dt = t - st->last;
        st->last = t;
        const ControlSnapshot& s = controller->snapshot();
        const auto next = [&] {
            ++st->phase;
            st->phaseStart = t;
        };
        const double u = t - st->phaseStart;
        switch (st->phase) {
        case 0:
            if (t > 0.5 && s.state == SafetyState::Ready) {
                controller->send(OperatorCommand{OperatorAction::Tare, 0, {}});
                controller->setTarget(target.x(), target.y(), target.z());
                next();
            }
            break;
        case 1:
            if (u > 0.4) {
                controller->engage(true);
                next();
            }
            break;
        case 2: // aim: move the hand towards the target's image over 3 s
            if (s.state != SafetyState::Align) break;
            hand->setPose(aim * std::min(1.0, u / 3.0), hand->handle());
            if (u > 3.0 && s.step == ProcedureStep::Insert) {
                controller->lockOrientation(true);
                next();
            }
            break;
        case 3: // insert: push the handle at 10 mm/s (the needle follows at 5 mm/s)
            if (s.state != SafetyState::Insert) break;
            if (s.step == ProcedureStep::Check) // at the target's depth, still aligned: go on
                controller->send(OperatorCommand{
                    OperatorAction::Procedure, static_cast<std::uint8_t>(ProcedureTrigger::Continue), {}});
            if (s.step == ProcedureStep::Retract || s.step == ProcedureStep::Done) {
                // "Target reached": the hand stops where the handle is.
                hand->setPose(hand->mu(), s.sample.handlePosition);
                next();
                break;
            }
            // Slower over the last 5 mm, as an operator would.
            hand->setPose(hand->mu(), hand->handle() + (s.measurements.depthToTarget < 0.005 ? 0.003 : 0.010) * dt);
            break;
        default: break;
        }
    });
    scriptTimer.start(ConsoleController::kDisplayIntervalMs);
}

} // namespace ns::ui
