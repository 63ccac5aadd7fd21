#include "ui/live_text.hpp"

#include <QLabel>

namespace ns::ui {

LiveText::LiveText(QLabel* label) : label_(label)
{
    timer_.setSingleShot(true);
    timer_.setTimerType(Qt::PreciseTimer); // a coarse timer may fire 5 % early: inside the interval
    QObject::connect(&timer_, &QTimer::timeout, label_, [this] { show(); });
}

void LiveText::set(const QString& text)
{
    next_ = text;
    if (label_->text() == text) {
        timer_.stop(); // what waited is no longer news
        return;
    }
    const qint64 age = shown_.isValid() ? shown_.elapsed() : kIntervalMs;
    if (age >= kIntervalMs) {
        timer_.stop();
        show();
    } else if (!timer_.isActive()) {
        timer_.start(static_cast<int>(kIntervalMs - age));
    }
}

void LiveText::show()
{
    label_->setText(next_);
    shown_.start();
}

} // namespace ns::ui
