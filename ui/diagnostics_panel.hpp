#pragma once
// The engineer's diagnostics dock: a live CAN frame monitor (cansniffer-like: id, direction,
// count, rate, last data, time since last, decoded meaning), the buses' counters and measured
// load, every node's NMT / drive state and heartbeat age, the EMCY history, a histogram of the
// loop's period error and compute time, and a candump trace started and stopped at run time.
// Reads the loop's snapshot and drains the frame monitor ring (its single consumer) at display
// rate on the GUI thread; it presents, the rig and the loop measure.
#include "core/control/control_cycle.hpp"
#include "ui/frame_monitor_model.hpp"

#include <QDateTime>
#include <QLabel>
#include <QString>
#include <QWidget>
#include <functional>
#include <vector>

class QGroupBox;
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

/// The trace file's default: an absolute path in `folder` (the session folder) named by the UTC
/// time, "needlesteer-trace-20261216T142501Z.log".
QString defaultTracePath(const QString& folder, const QDateTime& utc);
/// A trace path as typed or chosen, absolute and clean: a relative one is taken in `folder` (the
/// session folder), never in the console's working directory.
QString absoluteTracePath(const QString& path, const QString& folder);

/// A label showing a file path whole, elided in the middle when it does not fit; the full path in
/// its tooltip and accessible description.
class PathLabel : public QLabel {
    Q_OBJECT
public:
    explicit PathLabel(QWidget* parent = nullptr);
    void setPath(const QString& path);
    const QString& path() const { return path_; }
    QSize minimumSizeHint() const override;

protected:
    void resizeEvent(QResizeEvent* event) override;

private:
    void elide();
    QString path_;
};

/// One tick of the histogram's y axis: a count (log scale), its label and its share of the cycles.
struct HistogramTick {
    std::uint64_t count = 0; ///< cycles
    QString label;           ///< "0", "1", "10", "100", "1k", "10k", ..., "1M"
    QString percent;         ///< of `total` cycles: "0.1 %", "10 %", "100 %" ("" when total is 0)
};
/// The y axis of a log-scale histogram whose tallest bar is `most` cycles out of `total`: 0, then
/// every power of ten up to the first one >= most (at least 1, 10).
std::vector<HistogramTick> histogramTicks(std::uint64_t most, std::uint64_t total);
/// Height (0..1) of a bar of `count` cycles on that axis (top tick at 1).
double histogramHeight(std::uint64_t count, std::uint64_t topTick);

/// Bars of one or two TimingBins (period error and compute time): cycles on a log-scale y axis
/// with numbered ticks (count on the left, share of all cycles on the right), axis titles, the
/// bins' ranges on the x axis.
class TimingHistogramView : public QWidget {
    Q_OBJECT
public:
    explicit TimingHistogramView(QWidget* parent = nullptr);
    void setBins(const TimingBins& periodError, const TimingBins& computeTime);
    const TimingBins& periodError() const { return period_; }
    const TimingBins& computeTime() const { return compute_; }
    /// The y axis as drawn (from the bins set).
    std::vector<HistogramTick> ticks() const;
    static QString yAxisTitle();
    static QString xAxisTitle();
    /// The plot area inside the axes (widget coordinates).
    QRectF plotArea() const;
    QSize sizeHint() const override { return {480, 200}; }

protected:
    void paintEvent(QPaintEvent* event) override;

private:
    void drawAxes(QPainter& p, const QRectF& area, const std::vector<HistogramTick>& ticks) const;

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
    /// At display rate: drains the frame monitor and adds the new EMCYs to the history; while the
    /// panel is visible also refreshes the frame table, the counters, nodes and histogram (hidden,
    /// they are brought up to date with the latest snapshot when it is shown).
    void update(const ControlSnapshot& snapshot);

    /// Arms the trace on every bus (bus 0 writes path, the others path.BUS.ext); false with the
    /// reason in traceError(). A relative path is taken in the trace folder.
    bool startTrace(const QString& path);
    /// Starts the trace at tracePath() (the Start trace button).
    bool startTrace() { return startTrace(tracePath()); }
    /// Where traces go by default (the session folder); resets a path not chosen by the engineer
    /// to defaultTracePath(folder, now).
    void setTraceFolder(const QString& folder);
    const QString& traceFolder() const { return traceFolder_; }
    /// The absolute file the next trace writes, as shown in the panel.
    const QString& tracePath() const { return tracePathValue_; }
    void setTracePath(const QString& path);
    /// "Choose…": asks for a file (by default a save-file dialog in the trace folder); tests
    /// replace the chooser. An empty answer keeps the path.
    void setFileChooser(std::function<QString(const QString& current)> chooser);
    void chooseTraceFile();
    PathLabel* tracePathLabel() const { return tracePathLabel_; }
    QPushButton* traceChooseButton() const { return traceChoose_; }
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

protected:
    void showEvent(QShowEvent* event) override;

private:
    void showFigures(const ControlSnapshot& s);
    /// The tabs' pages (frames, buses and nodes, loop timing) and the trace box under them.
    QWidget* buildFramePage(QWidget* tabs);
    QWidget* buildBusPage(QWidget* tabs);
    QWidget* buildLoopPage(QWidget* tabs);
    QGroupBox* buildTraceBox();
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
    PathLabel* tracePathLabel_ = nullptr;
    QPushButton* traceChoose_ = nullptr;
    QString traceFolder_;
    QString tracePathValue_;
    bool tracePathChosen_ = false;
    std::function<QString(const QString&)> chooser_;
    QPushButton* traceButton_ = nullptr;
    QLabel* traceLabel_ = nullptr;
    QString traceError_;
    std::uint64_t emcySeen_ = 0;
    std::vector<std::string> nodeNames_;
    ControlSnapshot latest_{};    ///< the last update's, shown when a hidden panel is shown
    bool figuresPending_ = false; ///< latest_ not shown yet
};

} // namespace ns::ui
