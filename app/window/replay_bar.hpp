#pragma once
// The replay transport bar: play/pause, step to the previous/next event, a seek slider with the
// time and the session's events marked on it (faults, emergency stops, punctures, steps: ui/
// replay_events), the replay speed (0.25x to 8x), and under it the event stepped to, in words.
// Drives a ReplayController and follows its time.
#include <QColor>
#include <QSlider>
#include <QWidget>
#include <vector>

class QComboBox;
class QLabel;
class QSlider;
class QToolButton;

namespace ns::app {

class ReplayController;

/// A seek slider with marks at fractions of its range, drawn as ticks above and below the groove.
class ReplaySeekSlider : public QSlider {
    Q_OBJECT
public:
    struct Mark {
        double fraction = 0; ///< 0..1 of the range
        QColor colour;
    };
    explicit ReplaySeekSlider(QWidget* parent = nullptr);
    void setMarks(std::vector<Mark> marks);
    const std::vector<Mark>& marks() const { return marks_; }
    /// The x pixel where a fraction of the range lies (the handle's centre there).
    int markX(double fraction) const;

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    std::vector<Mark> marks_;
};

class ReplayBar : public QWidget {
    Q_OBJECT
public:
    static constexpr int kSliderStepsPerSecond = 1000;

    explicit ReplayBar(ReplayController& controller, QWidget* parent = nullptr);

    // For tests.
    QToolButton* playButton() const { return play_; }
    QToolButton* previousEventButton() const { return previous_; }
    QToolButton* nextEventButton() const { return next_; }
    ReplaySeekSlider* slider() const { return slider_; }
    QLabel* eventLabel() const { return event_; }
    QLabel* timeLabel() const { return time_; }
    QComboBox* speedBox() const { return speed_; }

private:
    void showTime(double t);
    void showPlaying(bool playing);

    ReplayController& controller_;
    QToolButton* play_ = nullptr;
    QToolButton* previous_ = nullptr;
    QToolButton* next_ = nullptr;
    ReplaySeekSlider* slider_ = nullptr;
    QLabel* event_ = nullptr;
    QLabel* time_ = nullptr;
    QComboBox* speed_ = nullptr;
    bool following_ = false; ///< the slider is being moved to the controller's time
};

} // namespace ns::app
