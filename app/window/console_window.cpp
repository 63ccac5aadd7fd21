#include "app/window/console_window.hpp"

#include "app/console/console_controller.hpp"
#include "app/console/plan_review.hpp"
#include "ui/main_window.hpp"
#include "ui/plan_review_panel.hpp"

namespace ns::app {

void connectWindow(ConsoleController& controller, ui::MainWindow& window)
{
    ConsoleController* c = &controller;
    ui::MainWindow* w = &window;
    QObject::connect(w, &ui::MainWindow::engageRequested, c, &ConsoleController::engage);
    QObject::connect(w, &ui::MainWindow::clutchRequested, c, &ConsoleController::clutch);
    QObject::connect(w, &ui::MainWindow::lockOrientationRequested, c, &ConsoleController::lockOrientation);
    QObject::connect(w, &ui::MainWindow::nextStepRequested, c, &ConsoleController::nextStep);
    QObject::connect(w, &ui::MainWindow::retractRequested, c, &ConsoleController::retract);
    QObject::connect(w, &ui::MainWindow::setTargetRequested, c, &ConsoleController::setTarget);
    QObject::connect(w, &ui::MainWindow::emergencyStopRequested, c, &ConsoleController::emergencyStop);
    QObject::connect(w, &ui::MainWindow::rearmRequested, c, &ConsoleController::rearm);
    QObject::connect(w, &ui::MainWindow::releaseStopRequested, c, &ConsoleController::releaseEmergencyStop);
    QObject::connect(c, &ConsoleController::samplesTaken, w,
                     [w](const ControlSample* samples, std::size_t n) { w->appendSamples(samples, n); });
    QObject::connect(c, &ConsoleController::eventTaken, w, [w](const SessionEvent& e) { w->addEvent(e); });
    QObject::connect(c, &ConsoleController::polled, w, [w, c] { w->setViewState(c->viewState()); });
}

void connectPlanReview(PlanReview& review, ui::PlanReviewPanel& panel)
{
    PlanReview* r = &review;
    ui::PlanReviewPanel* p = &panel;
    QObject::connect(r, &PlanReview::changed, p, [p, r] { p->setState(r->viewState()); });
    QObject::connect(p, &ui::PlanReviewPanel::applyRequested, r, [r](quint64 id) { (void)r->apply(id); });
    QObject::connect(p, &ui::PlanReviewPanel::rejectRequested, r, [r](quint64 id) { (void)r->reject(id); });
    p->setState(r->viewState());
}

} // namespace ns::app
