#pragma once
// A label that shows a live figure (a depth, an error in degrees, ...), which changes at every poll
// of the loop while anything moves. Each new text of a word-wrapped label lays its panel out again
// (every wrapped label's height for its width): at display rate that was about a tenth of the GUI
// thread's time, for figures nobody reads 30 times a second. A new text is shown at once when the
// one before is at least kInterval old, else it waits (the latest one) and is shown when the
// interval is up: never more than kInterval behind.
#include <QElapsedTimer>
#include <QString>
#include <QTimer>

class QLabel;

namespace ns::ui {

class LiveText {
public:
    static constexpr int kIntervalMs = 100;
    explicit LiveText(QLabel* label);
    LiveText(const LiveText&) = delete;
    LiveText& operator=(const LiveText&) = delete;

    /// The label's next text: shown now, or within kIntervalMs.
    void set(const QString& text);
    /// A text waits to be shown.
    bool pending() const { return timer_.isActive(); }

private:
    void show();

    QLabel* label_;
    QString next_;
    QElapsedTimer shown_;
    QTimer timer_;
};

} // namespace ns::ui
