#pragma once
// The replay transport bar: play/pause, step to the previous/next event, a seek slider with the
// time, and the replay speed (0.25x to 8x). Drives a ReplayController and follows its time.
#include <QWidget>

class QComboBox;
class QLabel;
class QSlider;
class QToolButton;

namespace ns::ui {

class ReplayController;

class ReplayBar : public QWidget {
    Q_OBJECT
public:
    static constexpr int kSliderStepsPerSecond = 1000;

    explicit ReplayBar(ReplayController& controller, QWidget* parent = nullptr);

    // For tests.
    QToolButton* playButton() const { return play_; }
    QToolButton* previousEventButton() const { return previous_; }
    QToolButton* nextEventButton() const { return next_; }
    QSlider* slider() const { return slider_; }
    QLabel* timeLabel() const { return time_; }
    QComboBox* speedBox() const { return speed_; }

private:
    void showTime(double t);
    void showPlaying(bool playing);

    ReplayController& controller_;
    QToolButton* play_ = nullptr;
    QToolButton* previous_ = nullptr;
    QToolButton* next_ = nullptr;
    QSlider* slider_ = nullptr;
    QLabel* time_ = nullptr;
    QComboBox* speed_ = nullptr;
    bool following_ = false; ///< the slider is being moved to the controller's time
};

} // namespace ns::ui
