#pragma once
// The engineer's diagnostics dock: a live CAN frame monitor (cansniffer-like: id, direction,
// count, rate, last data, time since last, decoded meaning), the buses' counters and measured
// load, every node's NMT / drive state and heartbeat age, the EMCY history, a histogram of the
// loop's period error and compute time, and a candump trace started and stopped at run time.
// Reads the loop's snapshot and drains the frame monitor ring (its single consumer) at display
// rate on the GUI thread; it presents, the rig and the loop measure.
#include "core/control/control_cycle.hpp"
#include "ui/frame_monitor_model.hpp"

#include <QString>
#include <QWidget>
#include <vector>

class QLabel;
class QLineEdit;
class QPushButton;
class QTableView;
class QTableWidget;
class QTreeWidget;

namespace ns::rig {
class RigStack;
}

namespace ns::ui {

/// Label of TimingBins bin i ("< 5 us", "5-10 us", ..., ">= 10 ms").
QString timingBinLabel(std::size_t i);
/// Names of the CAN_ERR_* classes set in `classes` ("no ACK, bus error"), "none" for 0.
QString errorClassNames(std::uint32_t classes);

/// Bars of one or two TimingBins (period error and compute time), counts on a log scale.
class TimingHistogramView : public QWidget {
    Q_OBJECT
public:
    explicit TimingHistogramView(QWidget* parent = nullptr);
    void setBins(const TimingBins& periodError, const TimingBins& computeTime);
    const TimingBins& periodError() const { return period_; }
    const TimingBins& computeTime() const { return compute_; }
    QSize sizeHint() const override { return {420, 150}; }

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    TimingBins period_{};
    TimingBins compute_{};
};

class DiagnosticsPanel : public QWidget {
    Q_OBJECT
public:
    static constexpr std::size_t kMaxEmcyRows = 500;

    explicit DiagnosticsPanel(QWidget* parent = nullptr);

    /// The stack whose monitor ring and traces the panel uses (null: none; the panel then shows
    /// only what the snapshot carries). Clears the frame table.
    void attach(rig::RigStack* stack);
    rig::RigStack* stack() const { return stack_; }
    /// At display rate: drains the frame monitor, refreshes the frame table and the snapshot's
    /// counters, nodes, EMCYs and histogram.
    void update(const ControlSnapshot& snapshot);

    /// Arms the trace on every bus (bus 0 writes path, the others path.BUS.ext); false with the
    /// reason in traceError().
    bool startTrace(const QString& path);
    void stopTrace();
    const QString& traceError() const { return traceError_; }
    QString traceStatusText() const;

    FrameMonitorModel& monitor() { return *model_; }
    QTableView* frameTable() const { return frames_; }
    QTableWidget* busTable() const { return buses_; }
    QTableWidget* nodeTable() const { return nodes_; }
    QTreeWidget* emcyList() const { return emcy_; }
    TimingHistogramView* histogram() const { return histogram_; }
    std::uint64_t emcyShown() const { return emcySeen_; }

private:
    void updateBuses(const ControlSnapshot& s);
    void updateNodes(const ControlSnapshot& s);
    void updateEmcy(const ControlSnapshot& s);
    void updateTraceControls();
    void toggleTrace();

    rig::RigStack* stack_ = nullptr;
    FrameMonitorModel* model_ = nullptr;
    std::vector<can::MonitorRecord> drainBuffer_;
    QTableView* frames_ = nullptr;
    QLabel* monitorLabel_ = nullptr;
    QTableWidget* buses_ = nullptr;
    QLabel* decoderLabel_ = nullptr;
    QTableWidget* nodes_ = nullptr;
    QTreeWidget* emcy_ = nullptr;
    TimingHistogramView* histogram_ = nullptr;
    QLabel* loopLabel_ = nullptr;
    QLineEdit* tracePath_ = nullptr;
    QPushButton* traceButton_ = nullptr;
    QLabel* traceLabel_ = nullptr;
    QString traceError_;
    std::uint64_t emcySeen_ = 0;
    std::vector<std::string> nodeNames_;
};

} // namespace ns::ui
