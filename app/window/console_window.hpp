#pragma once
// Wires the window to the app layer's ConsoleController: the window's requests to the
// controller's slots, the controller's samples, events and view state into the window.
namespace ns::ui {
class MainWindow;
} // namespace ns::ui

namespace ns::app {

class ConsoleController;

/// Connects `window`'s requests to `controller` and draws every poll into the window.
void connectWindow(ConsoleController& controller, ui::MainWindow& window);

} // namespace ns::app
