#pragma once
// Wires the window to the app layer's ConsoleController: the window's requests to the
// controller's slots, the controller's samples, events and view state into the window.
namespace ns::ui {
class MainWindow;
class PlanReviewPanel;
} // namespace ns::ui

namespace ns::app {

class ConsoleController;
class PlanReview;

/// Connects `window`'s requests to `controller` and draws every poll into the window.
void connectWindow(ConsoleController& controller, ui::MainWindow& window);
/// Draws `review` in `panel` and sends the panel's Apply / Reject to it (the connections go with `review`).
void connectPlanReview(PlanReview& review, ui::PlanReviewPanel& panel);

} // namespace ns::app
