#include "app/window/replay_bar.hpp"

#include "app/window/replay_controller.hpp"
#include "ui/replay_events.hpp"

#include <QComboBox>
#include <QHBoxLayout>
#include <QLabel>
#include <QPainter>
#include <QSlider>
#include <QStyle>
#include <QStyleOptionSlider>
#include <QToolButton>
#include <QVBoxLayout>
#include <cmath>

namespace ns::app {

namespace {

QString clockText(double seconds)
{
    const double s = std::max(0.0, seconds);
    const int minutes = static_cast<int>(s / 60);
    return QStringLiteral("%1:%2").arg(minutes).arg(s - 60.0 * minutes, 6, 'f', 3, QLatin1Char('0'));
}

} // namespace

ReplaySeekSlider::ReplaySeekSlider(QWidget* parent) : QSlider(Qt::Horizontal, parent)
{
    setMinimumHeight(std::max(minimumSizeHint().height(), 24));
}

void ReplaySeekSlider::setMarks(std::vector<Mark> marks)
{
    marks_ = std::move(marks);
    update();
}

int ReplaySeekSlider::markX(double fraction) const
{
    QStyleOptionSlider opt;
    initStyleOption(&opt);
    const QRect groove = style()->subControlRect(QStyle::CC_Slider, &opt, QStyle::SC_SliderGroove, this);
    const QRect handle = style()->subControlRect(QStyle::CC_Slider, &opt, QStyle::SC_SliderHandle, this);
    const int span = std::max(1, groove.width() - handle.width());
    return groove.left() + handle.width() / 2 + static_cast<int>(std::lround(std::clamp(fraction, 0.0, 1.0) * span));
}

void ReplaySeekSlider::paintEvent(QPaintEvent* event)
{
    QSlider::paintEvent(event);
    QPainter p(this);
    const int tick = std::max(4, height() / 5);
    for (const Mark& m : marks_) {
        const int x = markX(m.fraction);
        p.fillRect(QRect(x - 1, 0, 3, tick), m.colour);
        p.fillRect(QRect(x - 1, height() - tick, 3, tick), m.colour);
    }
}

ReplayBar::ReplayBar(ReplayController& controller, QWidget* parent) : QWidget(parent), controller_(controller)
{
    setObjectName(QStringLiteral("replayBar"));
    auto* rows = new QVBoxLayout(this);
    rows->setContentsMargins(6, 2, 6, 2);
    rows->setSpacing(1);
    auto* layout = new QHBoxLayout;
    layout->setContentsMargins(0, 0, 0, 0);
    rows->addLayout(layout);
    const auto button = [this, layout](QStyle::StandardPixmap icon, const QString& tip) {
        auto* b = new QToolButton(this);
        b->setIcon(style()->standardIcon(icon));
        b->setToolTip(tip);
        b->setAccessibleName(tip);
        layout->addWidget(b);
        return b;
    };
    previous_ = button(QStyle::SP_MediaSkipBackward, tr("Previous event"));
    play_ = button(QStyle::SP_MediaPlay, tr("Play"));
    next_ = button(QStyle::SP_MediaSkipForward, tr("Next event"));
    slider_ = new ReplaySeekSlider(this);
    slider_->setAccessibleName(tr("Replay time"));
    const double span = std::max(0.0, controller_.endTime() - controller_.startTime());
    std::vector<ReplaySeekSlider::Mark> marks;
    for (const SessionEvent& e : controller_.reader().events())
        if (ui::isReplayMarker(e) && span > 0)
            marks.push_back({(e.time - controller_.startTime()) / span, ui::replayMarkerColour(e)});
    slider_->setMarks(std::move(marks));
    slider_->setToolTip(tr("Seek; marks: red faults, dark red emergency stops, magenta punctures, grey steps"));
    slider_->setRange(0, static_cast<int>(std::lround(span * kSliderStepsPerSecond)));
    slider_->setPageStep(kSliderStepsPerSecond * 5);
    slider_->setSingleStep(kSliderStepsPerSecond / 10);
    layout->addWidget(slider_, 1);
    time_ = new QLabel(this);
    time_->setObjectName(QStringLiteral("replayTime"));
    time_->setMinimumWidth(fontMetrics().horizontalAdvance(QStringLiteral("00:00.000 / 00:00.000")) + 8);
    layout->addWidget(time_);
    speed_ = new QComboBox(this);
    speed_->setToolTip(tr("Replay speed"));
    speed_->setAccessibleName(tr("Replay speed"));
    for (const double v : {0.25, 0.5, 1.0, 2.0, 4.0, 8.0})
        speed_->addItem(QStringLiteral("%1x").arg(v), v);
    speed_->setCurrentIndex(speed_->findData(controller_.speed()) >= 0 ? speed_->findData(controller_.speed()) : 2);
    layout->addWidget(speed_);
    event_ = new QLabel(tr("Previous / next event: step through the session's events"), this);
    event_->setObjectName(QStringLiteral("replayEvent"));
    event_->setAccessibleName(tr("Replay event"));
    event_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    event_->setMinimumWidth(120);
    event_->setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
    rows->addWidget(event_);

    connect(play_, &QToolButton::clicked, &controller_, &ReplayController::togglePlay);
    connect(previous_, &QToolButton::clicked, &controller_, &ReplayController::stepToPreviousEvent);
    connect(next_, &QToolButton::clicked, &controller_, &ReplayController::stepToNextEvent);
    connect(slider_, &QSlider::valueChanged, this, [this](int v) {
        if (!following_) controller_.seek(controller_.startTime() + static_cast<double>(v) / kSliderStepsPerSecond);
    });
    connect(speed_, &QComboBox::currentIndexChanged, this,
            [this](int i) { controller_.setSpeed(speed_->itemData(i).toDouble()); });
    connect(&controller_, &ReplayController::timeChanged, this, &ReplayBar::showTime);
    connect(&controller_, &ReplayController::eventReached, this, [this](int, const QString& line) {
        event_->setText(tr("Event: %1").arg(line));
        event_->setToolTip(line);
    });
    connect(&controller_, &ReplayController::playingChanged, this, &ReplayBar::showPlaying);
    connect(&controller_, &ReplayController::speedChanged, this, [this](double v) {
        const int i = speed_->findData(v);
        if (i >= 0 && i != speed_->currentIndex()) speed_->setCurrentIndex(i);
    });
    showTime(controller_.time());
    showPlaying(controller_.playing());
}

void ReplayBar::showTime(double t)
{
    const double rel = t - controller_.startTime();
    following_ = true;
    if (!slider_->isSliderDown()) slider_->setValue(static_cast<int>(std::lround(rel * kSliderStepsPerSecond)));
    following_ = false;
    time_->setText(clockText(rel) + QStringLiteral(" / ") + clockText(controller_.endTime() - controller_.startTime()));
}

void ReplayBar::showPlaying(bool playing)
{
    play_->setIcon(style()->standardIcon(playing ? QStyle::SP_MediaPause : QStyle::SP_MediaPlay));
    play_->setToolTip(playing ? tr("Pause") : tr("Play"));
}

} // namespace ns::app
