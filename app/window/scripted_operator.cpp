#include "app/window/scripted_operator.hpp"

#include "app/console/console_controller.hpp"
#include "app/scenario/console_script.hpp"
#include "app/window/console_runtime.hpp"
#include "hardware/sim/sim_stack.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QElapsedTimer>
#include <QTimer>
#include <optional>

namespace ns::app {

namespace {

/// The script's hand is the virtual-master dock, its buttons the controller's commands.
class ConsolePort : public scenario::OperatorPort {
public:
    ConsolePort(ConsoleController& controller, ui::VirtualMasterDock& dock) : controller_(controller), dock_(dock) {}
    void send(const OperatorCommand& command) override { controller_.send(command); }
    void moveHand(const Vec3& mu, double handle) override { dock_.setPose(mu, handle); }

private:
    ConsoleController& controller_;
    ui::VirtualMasterDock& dock_;
};

struct ScriptState {
    std::shared_ptr<scenario::Scenario> script;
    std::optional<ConsolePort> port;
    std::optional<scenario::ScriptedHand> hand;
    QElapsedTimer clock;
    double last = 0;
};

} // namespace

Result<std::shared_ptr<scenario::Scenario>> configureScript(const std::string& name, Json& config)
{
    if (name != "align-insert") return Error{"", "unknown --script '" + name + "' (align-insert)"};
    auto script = std::make_shared<scenario::AlignInsert>();
    const Result<scenario::Configured> configured = script->configure({}, config);
    if (!configured) return configured.error();
    return std::shared_ptr<scenario::Scenario>(std::move(script)); // align-insert plans nothing: never refused
}

void startScriptedOperator(ConsoleRuntime& runtime, std::shared_ptr<scenario::Scenario> script, QTimer& timer,
                           QObject* context)
{
    if (!script || !runtime.running() || !runtime.simStack()) return;
    auto st = std::make_shared<ScriptState>();
    st->script = std::move(script);
    st->clock.start();
    QObject::connect(&timer, &QTimer::timeout, context, [&runtime, st] {
        ConsoleController* controller = runtime.controller();
        ui::VirtualMasterDock* dock = runtime.virtualMaster();
        if (!controller || !dock || !runtime.simStack()) return;
        if (!st->hand) {
            st->port.emplace(*controller, *dock);
            st->hand.emplace(*st->port, runtime.simStack()->cycle().teleoperation(), dock->handle());
        }
        const ControlSnapshot& s = controller->snapshot();
        scenario::Observation o;
        o.t = st->clock.nsecsElapsed() * 1e-9;
        o.dt = o.t - st->last;
        st->last = o.t;
        o.state = s.state;
        o.step = s.step;
        o.measurements = s.measurements;
        o.sample = s.sample;
        st->script->step(o, *st->hand);
    });
    timer.start(ConsoleController::kDisplayIntervalMs);
}

} // namespace ns::app
