#pragma once
// The replay's side panel: the session's events as a list (time, kind, text; a click seeks the
// replay to the event; the row of the last event at the replay time is selected as it plays),
// accessible name "Replay events", and the operator's notes of the session, "Session notes".
#include <QTabWidget>

class QPlainTextEdit;
class QTableWidget;

namespace ns::app {

class ReplayController;

class ReplayPanel : public QTabWidget {
    Q_OBJECT
public:
    explicit ReplayPanel(ReplayController& controller, QWidget* parent = nullptr);

    QTableWidget* eventList() const { return events_; }
    QPlainTextEdit* notes() const { return notes_; }

private:
    void follow(double t);

    ReplayController& controller_;
    QTableWidget* events_ = nullptr;
    QPlainTextEdit* notes_ = nullptr;
    bool following_ = false;
};

} // namespace ns::app
