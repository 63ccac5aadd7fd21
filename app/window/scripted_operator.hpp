#pragma once
// `needlesteer-console --script align-insert`: the scenario library's script
// (app/scenario/console_script: AlignInsert, the same class `needlesteer scenario` tests) played
// on the console: its hand is the virtual-master dock, its buttons the controller, its eyes the
// snapshot, stepped by a GUI timer at the display rate.
#include "core/config/json_reader.hpp"
#include "core/text/result.hpp"

#include <memory>
#include <string>

class QObject;
class QTimer;

namespace ns::scenario {
class Scenario;
}

namespace ns::app {

class ConsoleRuntime;

/// The script `name` configured for this run (it may change `config`: align-insert moves the
/// target off the home axis); an Error for a name it does not know ("unknown --script 'NAME'
/// (align-insert)") or the field of the configuration it cannot use.
Result<std::shared_ptr<scenario::Scenario>> configureScript(const std::string& name, Json& config);

/// Steps `script` on `timer` against the running simulated stack of `runtime`; `context` owns
/// the timer's connection. Nothing happens when the runtime does not run on the simulated rig.
void startScriptedOperator(ConsoleRuntime& runtime, std::shared_ptr<scenario::Scenario> script, QTimer& timer,
                           QObject* context);

} // namespace ns::app
