#pragma once
// The targeting view: looking down the needle. The crosshair is the needle's axis, the dot the
// target's projection on the plane normal to the axis at the target's depth, the dashed circle
// the procedure's alignment tolerance at that depth, the arrow the master tilt still needed in
// the OPERATOR's frame (screen right = Right arrow key, screen up = Up arrow key, "forward"), the
// bar on the right the depth against the target's depth. Colour and text both say the state.
// Painted with QPainter from a GuidanceViewState (app/console/guidance fills it); decides nothing.
#include "ui/guidance_view.hpp"
#include "ui/live_text.hpp"

#include <QFont>
#include <QPointF>
#include <QRectF>
#include <QSize>
#include <QWidget>
#include <memory>

class QLabel;
class QPainter;

namespace ns::ui {

/// Where the view draws what, for a size (pure; the tests check the pixels at these points).
struct TargetingLayout {
    QRectF plot;                ///< the square looking down the needle
    QPointF centre;             ///< needle axis (crosshair)
    double radius = 0;          ///< px, plot radius
    double rangeMm = 0;         ///< the plot radius in mm of lateral offset (a 1-2-5 step)
    double toleranceRadius = 0; ///< px
    bool showTarget = false;    ///< a target to draw
    QPointF dot;                ///< target's projection (clamped onto the rim when outside the range)
    bool dotOutside = false;    ///< beyond the range: drawn on the rim as a half disc
    bool showArrow = false;     ///< tilt advice (Aligning and not aligned)
    QRectF depthBar;            ///< the depth gauge
    double depthFraction = 0;   ///< depth / target depth, 0..1
    QRectF caption;             ///< the state's word, top left (bold)
    QRectF forwardLabel;        ///< "fwd" beside the forward axis; below the caption where they would meet
};
/// `font`: the view's (the caption is its bold).
TargetingLayout targetingLayout(const GuidanceViewState& state, const QSize& size, const QFont& font = QFont());

/// The colours (exposed for the tests' pixel checks).
namespace targeting_colors {
inline constexpr unsigned kBackground = 0xff1e2227;
inline constexpr unsigned kTargetFar = 0xffff8c1a; ///< orange, like the target structure in the 3D view
inline constexpr unsigned kTargetAligned = 0xff3cc864;
inline constexpr unsigned kArrow = 0xff4aa3ff;
inline constexpr unsigned kTolerance = 0xff3cc864;
inline constexpr unsigned kDepth = 0xfff2c200; ///< yellow, like the tip dot in the 3D view
} // namespace targeting_colors

/// Paints the whole view into any painter (widget, QImage).
void paintTargeting(QPainter& p, const GuidanceViewState& state, const QSize& size);

class TargetingView : public QWidget {
    Q_OBJECT
public:
    explicit TargetingView(QWidget* parent = nullptr);
    void setState(const GuidanceViewState& state);
    const GuidanceViewState& state() const { return state_; }
    QSize sizeHint() const override { return {280, 220}; }
    QSize minimumSizeHint() const override { return {150, 120}; }

protected:
    void paintEvent(QPaintEvent*) override;

private:
    GuidanceViewState state_;
};

/// The view with the one-line guidance under it ("Alignment guidance").
class TargetingPanel : public QWidget {
    Q_OBJECT
public:
    explicit TargetingPanel(QWidget* parent = nullptr);
    void setState(const GuidanceViewState& state);
    TargetingView* view() const { return view_; }
    QLabel* line() const { return line_; }

private:
    TargetingView* view_;
    QLabel* line_;
    std::unique_ptr<LiveText> liveLine_; ///< the errors change at every poll
};

} // namespace ns::ui
