#pragma once
// Needle force against time with the insertion depth on a second axis, the force limit line and
// the session's events marked (punctures, faults, emergency stops, procedure steps), kept for the
// whole session. Samples go into a MinMaxSeries (10 min of raw samples, 4 h of summaries at
// 1 kHz); drawing is decimated to min/max per pixel column, so its cost does not grow with the
// session's length. By default the plot is live (the last N seconds); the scroll bar under it
// ("Force plot time"), a drag with the mouse or the wheel with Shift scroll back through the
// whole session, the "Live" button returns to the newest data. render() draws into any QPainter
// (the widget, an image, a PDF page for reports).
#include "core/session/session_types.hpp"
#include "ui/min_max_series.hpp"

#include <QPolygonF>
#include <QTimer>
#include <QWidget>
#include <array>
#include <vector>

class QScrollBar;
class QToolButton;

namespace ns::ui {

class ForcePlot : public QWidget {
    Q_OBJECT
public:
    static constexpr std::size_t kDefaultCapacity = 600000;  ///< raw samples: 10 min at 1 kHz
    static constexpr std::size_t kDefaultHistory = 14400000; ///< summarised: 4 h at 1 kHz
    static constexpr double kMaxWindowSeconds = 4 * 3600.0;
    /// Samples that draw no differently (the curves within half a pixel of the last requested
    /// picture) repaint the scrolling time axis at most this often (ms).
    static constexpr int kQuietRepaintMs = 250;

    /// What a marker stands for.
    enum class MarkerKind : std::uint8_t { Puncture, Fault, EmergencyStop, Step };
    struct Marker {
        double time = 0;
        MarkerKind kind = MarkerKind::Puncture;
        double force = 0;
        double depth = 0;
        ProcedureStep step = ProcedureStep::SetTargetAndEntry;
    };

    explicit ForcePlot(QWidget* parent = nullptr, std::size_t capacity = kDefaultCapacity,
                       std::size_t history = kDefaultHistory);

    /// One sample: time s, axial needle force N, insertion depth m.
    void appendSample(double time, double force, double depth);
    /// Samples from the loop (forceFiltered and needleDepth).
    void appendSamples(const ControlSample* samples, std::size_t count);
    /// Punctures, faults, emergency stops and procedure steps become markers; others are ignored.
    void addEvent(const SessionEvent& event);
    void clear();

    void setForceLimit(double newtons);
    double forceLimit() const { return forceLimit_; }
    /// Visible time span (s), clamped to [1, 4 h].
    void setWindowSeconds(double seconds);
    double windowSeconds() const { return window_; }
    /// Upper end of the depth axis (m); the axis starts at 0.
    void setDepthAxisMax(double metres);

    /// Live: the window ends at the newest sample. Otherwise it ends at viewEnd().
    bool isLive() const { return live_; }
    void goLive();
    /// Scrolls so that the window ends at t (s); not live unless t is at the newest sample.
    void scrollTo(double endTime);
    /// The time range drawn by the next render (s).
    std::pair<double, double> visibleRange() const;
    QScrollBar* timeScrollBar() const { return scroll_; }
    QToolButton* liveButton() const { return liveButton_; }

    /// Draws the whole plot into rect of painter.
    void render(QPainter& painter, const QRectF& rect);

    /// Points of the force / depth polylines drawn by the last render (at most 2 per column).
    std::size_t lastForcePointCount() const { return static_cast<std::size_t>(forceLine_.size()); }
    std::size_t lastDepthPointCount() const { return static_cast<std::size_t>(depthLine_.size()); }
    /// Plot-area rectangle and axis ranges of the last render, for tests.
    QRectF lastPlotArea() const { return plotArea_; }
    double lastForceAxisMin() const { return forceMin_; }
    double lastForceAxisMax() const { return forceMax_; }
    /// Legend entries and axis titles (force, depth, time) drawn by the last render.
    const std::vector<QRectF>& lastLegendRects() const { return legendRects_; }
    const std::array<QRectF, 3>& lastAxisTitleRects() const { return axisTitleRects_; }
    /// Markers drawn by the last render.
    std::size_t lastMarkersDrawn() const { return markersDrawn_; }
    std::size_t markerCount() const { return markers_.size(); }
    const std::vector<Marker>& markers() const { return markers_; }
    const MinMaxSeries& series() const { return series_; }
    /// Paint events handled and the time spent in them (s).
    std::uint64_t paintCount() const { return paints_; }
    double paintSeconds() const { return paintSeconds_; }

    QSize sizeHint() const override { return {640, 240}; }
    QSize minimumSizeHint() const override { return {240, 140}; }

signals:
    void windowSecondsChanged(double seconds);
    void liveChanged(bool live);

protected:
    void paintEvent(QPaintEvent* event) override;
    void resizeEvent(QResizeEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;
    void mousePressEvent(QMouseEvent* event) override;
    void mouseMoveEvent(QMouseEvent* event) override;
    void contextMenuEvent(QContextMenuEvent* event) override;

private:
    struct Frame; // the mappings of one render
    void setLive(bool live);
    /// The scroll bar's range, page and value from the data and the view. `onlyIfVisible`
    /// (new samples, live): skipped while the growth since the last sync moves the handle by
    /// less than half a pixel (a repaint of the bar at every poll was most of the idle plot's cost).
    void syncScrollBar(bool onlyIfVisible = false);
    void onScrolled(int value);
    QRectF plotRect() const;
    double layoutLegend(QPainter& p, const QRectF& rect, bool draw);
    void renderAxes(QPainter& p, const QRectF& rect, const Frame& f);
    void renderCurves(QPainter& p, const Frame& f, std::span<const MinMaxSeries::Column> cols);
    void renderMarkers(QPainter& p, const Frame& f);
    /// A sample's curves lie beyond half a pixel (of the last render's axes) from the last shown.
    bool drawsDifferently(double force, double depth) const;
    /// After samples were appended: repaint now if they draw differently, else at the quiet rate.
    void samplesAppended(bool different, double newestForce, double newestDepth);

    MinMaxSeries series_;
    std::vector<MinMaxSeries::Column> columns_;
    QPolygonF forceLine_, depthLine_;
    std::vector<Marker> markers_;
    double forceLimit_ = 4.0;
    double window_ = 10.0;
    double depthMax_ = 0.080;
    bool live_ = true;
    double viewEnd_ = 0;
    bool syncing_ = false;
    double dragX_ = 0, dragEnd_ = 0;
    QScrollBar* scroll_ = nullptr;
    QToolButton* liveButton_ = nullptr;
    QRectF plotArea_;
    double forceMin_ = 0, forceMax_ = 1;
    std::vector<QRectF> legendRects_;
    std::array<QRectF, 3> axisTitleRects_{};
    std::size_t markersDrawn_ = 0;
    std::uint64_t paints_ = 0;
    double paintSeconds_ = 0;
    QTimer quietRepaint_;                    ///< single shot: the time axis of samples that draw no differently
    double shownForce_ = 0, shownDepth_ = 0; ///< the newest sample's values when a repaint was last asked
    bool haveShown_ = false;
};

} // namespace ns::ui
