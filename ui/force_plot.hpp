#pragma once
// Needle force against time with the insertion depth on a second axis, the force limit line and
// the puncture (and fault) events marked. Samples go into a MinMaxSeries ring; drawing is
// decimated to min/max per pixel column, so 1 kHz data over a long window stays cheap.
// render() draws into any QPainter (the widget, an image, a PDF page for reports).
#include "core/session/session_types.hpp"
#include "ui/min_max_series.hpp"

#include <QPolygonF>
#include <QWidget>
#include <array>
#include <vector>

namespace ns::ui {

class ForcePlot : public QWidget {
    Q_OBJECT
public:
    static constexpr std::size_t kDefaultCapacity = 600000; ///< 10 min at 1 kHz
    static constexpr std::size_t kMarkerCapacity = 128;

    explicit ForcePlot(QWidget* parent = nullptr, std::size_t capacity = kDefaultCapacity);

    /// One sample: time s, axial needle force N, insertion depth m.
    void appendSample(double time, double force, double depth);
    /// Samples from the loop (forceFiltered and needleDepth).
    void appendSamples(const ControlSample* samples, std::size_t count);
    /// Puncture and fault events become markers; other kinds are ignored.
    void addEvent(const SessionEvent& event);
    void clear();

    void setForceLimit(double newtons);
    double forceLimit() const { return forceLimit_; }
    /// Visible time span (s), clamped to [1, 600].
    void setWindowSeconds(double seconds);
    double windowSeconds() const { return window_; }
    /// Upper end of the depth axis (m); the axis starts at 0.
    void setDepthAxisMax(double metres);

    /// Draws the whole plot into rect of painter.
    void render(QPainter& painter, const QRectF& rect);

    /// Points of the force / depth polylines drawn by the last render (at most 2 per column).
    std::size_t lastForcePointCount() const { return static_cast<std::size_t>(forceLine_.size()); }
    std::size_t lastDepthPointCount() const { return static_cast<std::size_t>(depthLine_.size()); }
    /// Plot-area rectangle and axis ranges of the last render, for tests.
    QRectF lastPlotArea() const { return plotArea_; }
    double lastForceAxisMin() const { return forceMin_; }
    double lastForceAxisMax() const { return forceMax_; }
    std::size_t markerCount() const { return markerCount_; }
    const MinMaxSeries& series() const { return series_; }
    /// Paint events handled and the time spent in them (s).
    std::uint64_t paintCount() const { return paints_; }
    double paintSeconds() const { return paintSeconds_; }

    QSize sizeHint() const override { return {640, 220}; }
    QSize minimumSizeHint() const override { return {240, 120}; }

signals:
    void windowSecondsChanged(double seconds);

protected:
    void paintEvent(QPaintEvent* event) override;
    void wheelEvent(QWheelEvent* event) override;
    void contextMenuEvent(QContextMenuEvent* event) override;

private:
    struct Marker {
        double time = 0;
        SessionEventKind kind = SessionEventKind::Puncture;
        double force = 0;
        double depth = 0;
    };

    MinMaxSeries series_;
    std::vector<MinMaxSeries::Column> columns_;
    QPolygonF forceLine_, depthLine_;
    std::array<Marker, kMarkerCapacity> markers_{};
    std::size_t markerHead_ = 0, markerCount_ = 0;
    double forceLimit_ = 4.0;
    double window_ = 10.0;
    double depthMax_ = 0.080;
    QRectF plotArea_;
    double forceMin_ = 0, forceMax_ = 1;
    std::uint64_t paints_ = 0;
    double paintSeconds_ = 0;
};

} // namespace ns::ui
