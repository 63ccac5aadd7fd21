#include "app/window/console_window.hpp"

#include "app/console/console_controller.hpp"
#include "ui/main_window.hpp"

namespace ns::ui {

void connectWindow(ConsoleController& controller, MainWindow& window)
{
    ConsoleController* c = &controller;
    MainWindow* w = &window;
    QObject::connect(w, &MainWindow::engageRequested, c, &ConsoleController::engage);
    QObject::connect(w, &MainWindow::clutchRequested, c, &ConsoleController::clutch);
    QObject::connect(w, &MainWindow::lockOrientationRequested, c, &ConsoleController::lockOrientation);
    QObject::connect(w, &MainWindow::nextStepRequested, c, &ConsoleController::nextStep);
    QObject::connect(w, &MainWindow::retractRequested, c, &ConsoleController::retract);
    QObject::connect(w, &MainWindow::setTargetRequested, c, &ConsoleController::setTarget);
    QObject::connect(w, &MainWindow::emergencyStopRequested, c, &ConsoleController::emergencyStop);
    QObject::connect(w, &MainWindow::rearmRequested, c, &ConsoleController::rearm);
    QObject::connect(w, &MainWindow::releaseStopRequested, c, &ConsoleController::releaseEmergencyStop);
    QObject::connect(c, &ConsoleController::samplesTaken, w,
                     [w](const ControlSample* samples, std::size_t n) { w->appendSamples(samples, n); });
    QObject::connect(c, &ConsoleController::eventTaken, w, [w](const SessionEvent& e) { w->addEvent(e); });
    QObject::connect(c, &ConsoleController::polled, w, [w, c] { w->setViewState(c->viewState()); });
}

} // namespace ns::ui
