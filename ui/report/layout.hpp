#pragma once
// The report's page layout (internal to ui/report/): A4 page geometry, the page flow with header
// and footer (Doc: a cursor in millimetres, new pages, headings, wrapped paragraphs, key/value
// rows), plot frames with nice ticks (Plot), colours and number formats. Qt Gui only.
#include "core/procedure/procedure.hpp"
#include "core/session/session_types.hpp"

#include <QColor>
#include <QFont>
#include <QPainter>
#include <QPainterPath>
#include <QPdfWriter>
#include <QString>
#include <limits>
#include <utility>
#include <vector>

namespace ns::ui::report {

inline constexpr double kPageW = 210, kPageH = 297;                       // mm, A4
inline constexpr double kLeft = 18, kRight = 18, kTop = 22, kBottom = 20; // mm
inline constexpr double kContentW = kPageW - kLeft - kRight;
inline constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

/// The colour of a procedure step (timeline, plot bands).
QColor stepColor(ProcedureStep s);
/// v with `decimals` decimals, locale-independent ("12.50").
QString num(double v, int decimals);
/// "12.3 s", or "2 min 5.0 s (125.0 s)" from a minute on.
QString duration(double s);
/// A state or step transition "a -> b", a puncture's "N, mm"; empty for other events.
QString eventTransition(const SessionEvent& e);
/// A "nice" tick step (1, 2 or 5 times a power of ten) for about `wanted` ticks over `range`.
double tickStep(double range, int wanted);

struct Range {
    double lo = std::numeric_limits<double>::infinity();
    double hi = -std::numeric_limits<double>::infinity();
    /// Widens the range to v (non-finite values are ignored).
    void add(double v);
    bool valid() const { return lo <= hi; }
    /// Padded to nice ticks; a degenerate range gets `minWidth`; a range starting or ending at
    /// zero stays there.
    Range padded(double minWidth) const;
};

/// The page flow: a cursor in millimetres from the top, new pages with header and footer.
class Doc {
public:
    Doc(QPdfWriter& writer, QPainter& painter, QString header);
    double mm(double v) const { return v * scale_; }
    QRectF rect(double x, double y, double w, double h) const { return QRectF(mm(x), mm(y), mm(w), mm(h)); }
    QPainter& painter() { return p_; }
    int pages() const { return page_; }
    double y = kTop;

    void newPage();
    /// A new page unless `heightMm` still fits above the bottom margin.
    void ensure(double heightMm);
    void font(double pt, bool bold = false, bool mono = false);
    void heading(const QString& text, double pt = 13);
    /// Word-wrapped text (on a new page when it does not fit); returns its height (mm).
    double paragraph(const QString& text, double pt = 9, double x = kLeft, double width = kContentW);
    void keyValues(const std::vector<std::pair<QString, QString>>& rows, double keyWidth = 48, double pt = 9.5);

private:
    void decorate();

    QPdfWriter& w_;
    QPainter& p_;
    QString header_;
    double scale_ = 1;
    int page_ = 1;
};

/// A plot frame in millimetres: axes with nice ticks, a title, a clip for the data.
class Plot {
public:
    Plot(Doc& doc, double x, double y, double w, double h, Range xr, Range yr, QString title, QString xLabel,
         QString yLabel);
    QPointF map(double x, double y) const;
    const QRectF& area() const { return area_; }
    void clip(bool on);
    void band(double x0, double x1, QColor c);
    void line(const std::vector<QPointF>& pts, const QPen& pen);
    void marker(double x, double y, const QString& text, QColor c);

private:
    void ticks();
    static QString label(double v, double step);
    Doc& doc_;
    Range xr_, yr_;
    QRectF area_;
};

} // namespace ns::ui::report
