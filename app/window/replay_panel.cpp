#include "app/window/replay_panel.hpp"

#include "app/window/replay_controller.hpp"
#include "ui/replay_events.hpp"

#include <QHeaderView>
#include <QPlainTextEdit>
#include <QTableWidget>
#include <algorithm>

namespace ns::app {

ReplayPanel::ReplayPanel(ReplayController& controller, QWidget* parent) : QTabWidget(parent), controller_(controller)
{
    setObjectName(QStringLiteral("replayPanel"));
    const auto& events = controller_.reader().events();
    events_ = new QTableWidget(static_cast<int>(events.size()), 3, this);
    events_->setObjectName(QStringLiteral("replayEvents"));
    events_->setAccessibleName(tr("Replay events"));
    events_->setHorizontalHeaderLabels({tr("Time (s)"), tr("Kind"), tr("What")});
    events_->verticalHeader()->hide();
    events_->setEditTriggers(QAbstractItemView::NoEditTriggers);
    events_->setSelectionBehavior(QAbstractItemView::SelectRows);
    events_->setSelectionMode(QAbstractItemView::SingleSelection);
    events_->horizontalHeader()->setStretchLastSection(true);
    events_->setWordWrap(false);
    for (int i = 0; i < static_cast<int>(events.size()); ++i) {
        const SessionEvent& e = events[static_cast<std::size_t>(i)];
        const QString text = ui::replayEventText(e);
        auto* time = new QTableWidgetItem(QString::number(e.time - controller_.startTime(), 'f', 2));
        time->setTextAlignment(Qt::AlignRight | Qt::AlignVCenter);
        auto* kind = new QTableWidgetItem(ui::replayEventKind(e));
        if (ui::isReplayMarker(e)) kind->setForeground(ui::replayMarkerColour(e));
        auto* what = new QTableWidgetItem(text);
        what->setToolTip(text);
        events_->setItem(i, 0, time);
        events_->setItem(i, 1, kind);
        events_->setItem(i, 2, what);
    }
    events_->resizeColumnToContents(0);
    events_->resizeColumnToContents(1);
    addTab(events_, tr("Events (%1)").arg(events.size()));

    notes_ = new QPlainTextEdit(this);
    notes_->setObjectName(QStringLiteral("sessionNotes"));
    notes_->setAccessibleName(tr("Session notes"));
    notes_->setReadOnly(true);
    const QString text = controller_.notes();
    notes_->setPlainText(text.isEmpty() ? tr("(The operator wrote no notes in this session.)") : text);
    addTab(notes_, text.isEmpty() ? tr("Notes (none)") : tr("Notes"));

    connect(events_, &QTableWidget::cellClicked, this, [this](int row, int) {
        if (!following_) controller_.seekToEvent(row);
    });
    connect(events_, &QTableWidget::cellActivated, this, [this](int row, int) {
        if (!following_) controller_.seekToEvent(row);
    });
    connect(&controller_, &ReplayController::timeChanged, this, &ReplayPanel::follow);
    connect(&controller_, &ReplayController::eventReached, this, [this](int index, const QString&) {
        following_ = true;
        events_->selectRow(index);
        following_ = false;
    });
    follow(controller_.time());
}

// While playing, the last event at or before the replay time is the current row.
void ReplayPanel::follow(double t)
{
    const auto& events = controller_.reader().events();
    const auto it = std::upper_bound(events.begin(), events.end(), t + 1e-9,
                                     [](double v, const SessionEvent& e) { return v < e.time; });
    const int row = static_cast<int>(it - events.begin()) - 1;
    if (row < 0 || row == events_->currentRow()) return;
    if (events_->currentRow() >= 0 &&
        events[static_cast<std::size_t>(events_->currentRow())].time == events[static_cast<std::size_t>(row)].time)
        return; // an event at the same time is already selected
    following_ = true;
    events_->selectRow(row);
    following_ = false;
}

} // namespace ns::app
