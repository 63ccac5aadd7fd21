#include "ui/diagnostics_panel.hpp"

#include "hardware/can/bus_load.hpp"
#include "hardware/can/can_error.hpp"
#include "hardware/canopen/canopen_codec.hpp"
#include "hardware/rig/rig_stack.hpp"

#include <QDir>
#include <QFileDialog>
#include <QFileInfo>
#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QLineEdit>
#include <QPainter>
#include <QPushButton>
#include <QResizeEvent>
#include <QSplitter>
#include <QTabWidget>
#include <QTableView>
#include <QTableWidget>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <algorithm>
#include <cmath>
#include <limits>

namespace ns::ui {
namespace {

QString durationText(std::int64_t ns)
{
    if (ns >= 1'000'000) return QStringLiteral("%1 ms").arg(static_cast<double>(ns) * 1e-6, 0, 'g', 3);
    return QStringLiteral("%1 us").arg(static_cast<double>(ns) * 1e-3, 0, 'g', 3);
}

QTableWidget* makeTable(int rows, const QStringList& headers, QWidget* parent)
{
    auto* t = new QTableWidget(rows, static_cast<int>(headers.size()), parent);
    t->setHorizontalHeaderLabels(headers);
    t->verticalHeader()->setVisible(false);
    t->setEditTriggers(QAbstractItemView::NoEditTriggers);
    t->setSelectionMode(QAbstractItemView::NoSelection);
    t->horizontalHeader()->setSectionResizeMode(QHeaderView::ResizeToContents);
    t->horizontalHeader()->setStretchLastSection(true);
    return t;
}

void setCell(QTableWidget* t, int row, int col, const QString& text, const QColor& colour = QColor())
{
    QTableWidgetItem* item = t->item(row, col);
    if (!item) {
        item = new QTableWidgetItem;
        t->setItem(row, col, item);
    }
    if (item->text() != text) item->setText(text);
    item->setForeground(colour.isValid() ? QBrush(colour) : QBrush());
}

const QColor kBad(200, 30, 30);
const QColor kWarn(200, 110, 20);

/// The frame monitor's table: a row per bus / id / direction, rows `rowHeight` px high.
QTableView* makeFrameTable(FrameMonitorModel* model, int rowHeight, QWidget* parent)
{
    auto* frames = new QTableView(parent);
    frames->setModel(model);
    frames->verticalHeader()->setVisible(false);
    frames->verticalHeader()->setDefaultSectionSize(rowHeight);
    frames->setSelectionMode(QAbstractItemView::NoSelection);
    frames->horizontalHeader()->setStretchLastSection(true);
    frames->setColumnWidth(FrameMonitorModel::Bus, 60);
    frames->setColumnWidth(FrameMonitorModel::Direction, 36);
    frames->setColumnWidth(FrameMonitorModel::Id, 56);
    frames->setColumnWidth(FrameMonitorModel::Count, 70);
    frames->setColumnWidth(FrameMonitorModel::Rate, 70);
    frames->setColumnWidth(FrameMonitorModel::Data, 190);
    frames->setColumnWidth(FrameMonitorModel::Age, 70);
    frames->setColumnWidth(FrameMonitorModel::Kind, 80);
    return frames;
}

/// The EMCY history: a row per emergency message received.
QTreeWidget* makeEmcyList(QWidget* parent)
{
    using P = DiagnosticsPanel;
    auto* emcy = new QTreeWidget(parent);
    emcy->setRootIsDecorated(false);
    emcy->setHeaderLabels(
        {P::tr("Time (s)"), P::tr("Node"), P::tr("Code"), P::tr("Meaning"), P::tr("Register"), P::tr("Vendor")});
    emcy->header()->setSectionResizeMode(QHeaderView::ResizeToContents);
    return emcy;
}

} // namespace

QString timingBinLabel(std::size_t i)
{
    const auto& e = kTimingBinEdgesNs;
    if (i == 0) return QStringLiteral("< ") + durationText(e[0]);
    if (i >= e.size()) return QStringLiteral(">= ") + durationText(e.back());
    return durationText(e[i - 1]) + QStringLiteral(" - ") + durationText(e[i]);
}

QString errorClassNames(std::uint32_t c)
{
    namespace err = can::err;
    QStringList n;
    if (c & err::kTxTimeout) n << QStringLiteral("TX timeout");
    if (c & err::kLostArbitration) n << QStringLiteral("lost arbitration");
    if (c & err::kController) n << QStringLiteral("controller");
    if (c & err::kProtocol) n << QStringLiteral("protocol");
    if (c & err::kTransceiver) n << QStringLiteral("transceiver");
    if (c & err::kNoAck) n << QStringLiteral("no ACK");
    if (c & err::kBusOff) n << QStringLiteral("bus-off");
    if (c & err::kBusError) n << QStringLiteral("bus error");
    if (c & err::kRestarted) n << QStringLiteral("restarted");
    if (c & err::kCounters) n << QStringLiteral("counters");
    return n.isEmpty() ? QStringLiteral("none") : n.join(QStringLiteral(", "));
}

QString defaultTracePath(const QString& folder, const QDateTime& utc)
{
    return absoluteTracePath(
        QStringLiteral("needlesteer-trace-%1.log").arg(utc.toUTC().toString(QStringLiteral("yyyyMMdd'T'HHmmss'Z'"))),
        folder);
}

QString absoluteTracePath(const QString& path, const QString& folder)
{
    const QString p = path.trimmed();
    if (p.isEmpty()) return {};
    const QString base = folder.isEmpty() ? QDir::currentPath() : folder;
    return QDir::cleanPath(QDir(base).absoluteFilePath(p));
}

PathLabel::PathLabel(QWidget* parent) : QLabel(parent)
{
    setTextInteractionFlags(Qt::TextSelectableByMouse);
    setSizePolicy(QSizePolicy::Ignored, QSizePolicy::Preferred);
}

void PathLabel::setPath(const QString& path)
{
    path_ = path;
    setToolTip(path);
    setAccessibleDescription(path);
    elide();
}

QSize PathLabel::minimumSizeHint() const
{
    return {fontMetrics().horizontalAdvance(QStringLiteral("/…/x.log")), QLabel::minimumSizeHint().height()};
}

void PathLabel::resizeEvent(QResizeEvent* event)
{
    QLabel::resizeEvent(event);
    elide();
}

void PathLabel::elide()
{
    const QString shown = fontMetrics().elidedText(path_, Qt::ElideMiddle, std::max(20, contentsRect().width()));
    if (shown != text()) setText(shown);
}

std::vector<HistogramTick> histogramTicks(std::uint64_t most, std::uint64_t total)
{
    const auto percentOf = [total](std::uint64_t c) {
        if (total == 0) return QString();
        const double pc = 100.0 * static_cast<double>(c) / static_cast<double>(total);
        return QStringLiteral("%1 %").arg(pc >= 1 || pc == 0 ? QString::number(pc, 'f', 0)
                                                             : QString::number(pc, 'g', 2));
    };
    std::vector<HistogramTick> ticks{{0, QStringLiteral("0"), percentOf(0)}};
    static const char* kSuffix[] = {"", "k", "M", "G", "T"};
    std::uint64_t v = 1;
    for (int exp = 0;; ++exp) {
        const int group = exp / 3;
        const std::uint64_t mantissa = v / static_cast<std::uint64_t>(std::pow(1000.0, group));
        ticks.push_back({v, QString::number(mantissa) + QLatin1String(kSuffix[std::min(group, 4)]), percentOf(v)});
        if ((v >= most && exp >= 1) || v > std::numeric_limits<std::uint64_t>::max() / 10) break;
        v *= 10;
    }
    return ticks;
}

double histogramHeight(std::uint64_t count, std::uint64_t topTick)
{
    if (count == 0 || topTick == 0) return 0;
    return std::min(1.0, std::log10(static_cast<double>(count) + 1) / std::log10(static_cast<double>(topTick) + 1));
}

TimingHistogramView::TimingHistogramView(QWidget* parent) : QWidget(parent)
{
    setMinimumHeight(150);
    setAccessibleName(tr("Loop timing histogram"));
}

void TimingHistogramView::setBins(const TimingBins& periodError, const TimingBins& computeTime)
{
    if (periodError.count == period_.count && computeTime.count == compute_.count) return;
    period_ = periodError;
    compute_ = computeTime;
    setAccessibleDescription(
        tr("%1 on the y axis (left; share of all cycles on the right), %2 on the x axis; %3 cycles")
            .arg(yAxisTitle(), xAxisTitle())
            .arg(static_cast<qulonglong>(period_.total())));
    QWidget::update();
}

std::vector<HistogramTick> TimingHistogramView::ticks() const
{
    std::uint64_t most = 1;
    for (std::size_t i = 0; i < kTimingBins; ++i)
        most = std::max({most, period_.count[i], compute_.count[i]});
    return histogramTicks(most, period_.total());
}

QString TimingHistogramView::yAxisTitle()
{
    return tr("cycles (log)");
}

QString TimingHistogramView::xAxisTitle()
{
    return tr("time per cycle (bin)");
}

QRectF TimingHistogramView::plotArea() const
{
    const QFontMetrics fm = fontMetrics();
    const int left = fm.height() + fm.horizontalAdvance(QStringLiteral("100k")) + 10; // title + tick labels
    const int right = fm.horizontalAdvance(QStringLiteral("100 %")) + 8;
    const int top = fm.height() + 6;        // legend
    const int bottom = fm.height() * 3 + 6; // bin labels (two lines) + x title
    return QRectF(left, top, std::max(10, width() - left - right), std::max(10, height() - top - bottom));
}

void TimingHistogramView::drawAxes(QPainter& p, const QRectF& area, const std::vector<HistogramTick>& ticks) const
{
    const QFontMetrics fm = fontMetrics();
    const std::uint64_t topTick = ticks.back().count;
    for (const HistogramTick& t : ticks) {
        const double y = area.bottom() - area.height() * histogramHeight(t.count, topTick);
        p.setPen(QPen(palette().mid().color(), 0, t.count == 0 ? Qt::SolidLine : Qt::DotLine));
        p.drawLine(QPointF(area.left(), y), QPointF(area.right(), y));
        p.setPen(palette().text().color());
        p.drawText(QRectF(area.left() - 60 - 4, y - fm.height() / 2.0, 60, fm.height()),
                   Qt::AlignRight | Qt::AlignVCenter, t.label);
        p.drawText(QRectF(area.right() + 4, y - fm.height() / 2.0, 60, fm.height()), Qt::AlignLeft | Qt::AlignVCenter,
                   t.percent);
    }
    p.setPen(palette().text().color());
    p.drawLine(area.bottomLeft(), area.topLeft());
    // Axis titles: y rotated along the left edge, x under the bin labels.
    p.save();
    p.translate(fm.ascent(), area.center().y());
    p.rotate(-90);
    p.drawText(QRectF(-area.height() / 2 - 40, -fm.ascent(), area.height() + 80, fm.height()), Qt::AlignCenter,
               yAxisTitle());
    p.restore();
    p.drawText(QRectF(area.left(), height() - fm.height() - 2, area.width(), fm.height()), Qt::AlignCenter,
               xAxisTitle());
}

void TimingHistogramView::paintEvent(QPaintEvent*)
{
    QPainter p(this);
    p.fillRect(rect(), palette().base());
    const QFontMetrics fm = fontMetrics();
    const QRectF area = plotArea();
    const std::vector<HistogramTick> axis = ticks();
    const std::uint64_t topTick = axis.back().count;
    drawAxes(p, area, axis);
    const std::size_t n = kTimingBins;
    const double slot = area.width() / static_cast<double>(n);
    const QColor periodColour(40, 110, 200), computeColour(230, 140, 30);
    QFont small = p.font();
    small.setPointSizeF(small.pointSizeF() * 0.8);
    for (std::size_t i = 0; i < n; ++i) {
        const double x = area.left() + slot * static_cast<double>(i);
        const double hp = area.height() * histogramHeight(period_.count[i], topTick);
        const double hc = area.height() * histogramHeight(compute_.count[i], topTick);
        p.fillRect(QRectF(x + slot * 0.1, area.bottom() - hp, slot * 0.4, hp), periodColour);
        p.fillRect(QRectF(x + slot * 0.5, area.bottom() - hc, slot * 0.4, hc), computeColour);
        p.save();
        p.setFont(small);
        p.setPen(palette().text().color());
        p.drawText(QRectF(x, area.bottom() + 2, slot, fm.height() * 2),
                   Qt::AlignHCenter | Qt::AlignTop | Qt::TextWordWrap, timingBinLabel(i));
        p.restore();
    }
    p.setPen(palette().text().color());
    const double lx = area.left();
    p.fillRect(QRectF(lx, 4, 10, 10), periodColour);
    p.drawText(QPointF(lx + 14, 4 + fm.ascent()), tr("period error (wake - deadline)"));
    const double x2 = lx + 30 + fm.horizontalAdvance(tr("period error (wake - deadline)"));
    p.fillRect(QRectF(x2, 4, 10, 10), computeColour);
    p.drawText(QPointF(x2 + 14, 4 + fm.ascent()), tr("compute time"));
}

DiagnosticsPanel::DiagnosticsPanel(QWidget* parent) : QWidget(parent)
{
    setObjectName(QStringLiteral("diagnosticsPanel"));
    drainBuffer_.resize(4096);
    auto* layout = new QVBoxLayout(this);
    auto* tabs = new QTabWidget(this);
    layout->addWidget(tabs, 1);
    tabs->addTab(buildFramePage(tabs), tr("Frames"));
    tabs->addTab(buildBusPage(tabs), tr("Buses and nodes"));
    emcy_ = makeEmcyList(tabs);
    tabs->addTab(emcy_, tr("EMCY history"));
    tabs->addTab(buildLoopPage(tabs), tr("Loop timing"));
    layout->addWidget(buildTraceBox());
    chooser_ = [this](const QString& current) {
        return QFileDialog::getSaveFileName(this, tr("candump trace file"), current,
                                            tr("candump logs (*.log);;All files (*)"));
    };
    setTraceFolder(QDir::currentPath());
    updateTraceControls();
}

QWidget* DiagnosticsPanel::buildFramePage(QWidget* tabs)
{
    auto* framePage = new QWidget(tabs);
    auto* frameLayout = new QVBoxLayout(framePage);
    model_ = new FrameMonitorModel(rig::RigLayout{}, this);
    frames_ = makeFrameTable(model_, fontMetrics().height() + 4, framePage);
    frameLayout->addWidget(frames_, 1);
    auto* frameRow = new QHBoxLayout;
    monitorLabel_ = new QLabel(framePage);
    auto* clear = new QPushButton(tr("Clear"), framePage);
    connect(clear, &QPushButton::clicked, this, [this] { model_->clear(); });
    frameRow->addWidget(monitorLabel_, 1);
    frameRow->addWidget(clear);
    frameLayout->addLayout(frameRow);
    return framePage;
}

QWidget* DiagnosticsPanel::buildBusPage(QWidget* tabs)
{
    auto* busPage = new QWidget(tabs);
    auto* busLayout = new QVBoxLayout(busPage);
    buses_ = makeTable(0,
                       {tr("Bus"), tr("Load"), tr("In"), tr("Out"), tr("Send failures"), tr("Error frames"),
                        tr("Error classes"), tr("Kernel drops"), tr("State")},
                       busPage);
    busLayout->addWidget(buses_, 1);
    decoderLabel_ = new QLabel(busPage);
    decoderLabel_->setWordWrap(true);
    busLayout->addWidget(decoderLabel_);
    nodes_ = makeTable(static_cast<int>(kRigNodeCount),
                       {tr("Node"), tr("NMT"), tr("Drive"), tr("Heartbeat age (ms)"), tr("PDO age (ms)"), tr("EMCYs"),
                        tr("Last EMCY")},
                       busPage);
    for (int r = 0; r < static_cast<int>(kRigNodeCount); ++r)
        setCell(nodes_, r, 0, QString::fromLatin1(toString(static_cast<RigNode>(r))));
    busLayout->addWidget(nodes_, 2);
    return busPage;
}

QWidget* DiagnosticsPanel::buildLoopPage(QWidget* tabs)
{
    auto* loopPage = new QWidget(tabs);
    auto* loopLayout = new QVBoxLayout(loopPage);
    histogram_ = new TimingHistogramView(loopPage);
    loopLayout->addWidget(histogram_, 1);
    loopLabel_ = new QLabel(loopPage);
    loopLabel_->setWordWrap(true);
    loopLayout->addWidget(loopLabel_);
    return loopPage;
}

QGroupBox* DiagnosticsPanel::buildTraceBox()
{
    auto* traceBox = new QGroupBox(tr("candump trace of every console frame"), this);
    auto* traceLayout = new QVBoxLayout(traceBox);
    auto* traceRow = new QHBoxLayout;
    auto* fileCaption = new QLabel(tr("File:"), traceBox);
    tracePathLabel_ = new PathLabel(traceBox);
    tracePathLabel_->setObjectName(QStringLiteral("tracePath"));
    tracePathLabel_->setAccessibleName(tr("Trace file"));
    fileCaption->setBuddy(tracePathLabel_);
    traceChoose_ = new QPushButton(tr("Choose…"), traceBox);
    traceChoose_->setObjectName(QStringLiteral("traceChoose"));
    traceChoose_->setAccessibleName(tr("Choose the trace file"));
    connect(traceChoose_, &QPushButton::clicked, this, &DiagnosticsPanel::chooseTraceFile);
    traceButton_ = new QPushButton(tr("Start trace"), traceBox);
    traceButton_->setObjectName(QStringLiteral("traceStart"));
    connect(traceButton_, &QPushButton::clicked, this, &DiagnosticsPanel::toggleTrace);
    traceRow->addWidget(fileCaption);
    traceRow->addWidget(tracePathLabel_, 1);
    traceRow->addWidget(traceChoose_);
    traceRow->addWidget(traceButton_);
    traceLayout->addLayout(traceRow);
    traceLabel_ = new QLabel(traceBox);
    traceLabel_->setWordWrap(true);
    traceLayout->addWidget(traceLabel_);
    return traceBox;
}

void DiagnosticsPanel::setTraceFolder(const QString& folder)
{
    traceFolder_ = QDir::cleanPath(QDir(folder).absolutePath());
    if (!tracePathChosen_) {
        tracePathValue_ = defaultTracePath(traceFolder_, QDateTime::currentDateTimeUtc());
        tracePathLabel_->setPath(tracePathValue_);
    }
}

void DiagnosticsPanel::setTracePath(const QString& path)
{
    const QString p = absoluteTracePath(path, traceFolder_);
    if (p.isEmpty()) return;
    tracePathValue_ = p;
    tracePathChosen_ = true;
    tracePathLabel_->setPath(p);
}

void DiagnosticsPanel::setFileChooser(std::function<QString(const QString&)> chooser)
{
    chooser_ = std::move(chooser);
}

void DiagnosticsPanel::chooseTraceFile()
{
    if (!chooser_) return;
    const QString chosen = chooser_(tracePathValue_);
    if (!chosen.trimmed().isEmpty()) setTracePath(chosen);
    updateTraceControls();
}

void DiagnosticsPanel::attach(rig::RigStack* stack)
{
    stack_ = stack;
    model_->setLayout(stack ? stack->layout() : rig::RigLayout{});
    emcy_->clear();
    emcySeen_ = 0;
    traceError_.clear();
    if (stack) {
        nodeNames_.clear();
        for (const auto& n : stack->layout().nodes)
            nodeNames_.push_back(n.name);
    }
    updateTraceControls();
}

void DiagnosticsPanel::update(const ControlSnapshot& s)
{
    if (stack_) {
        can::FrameMonitorRing& ring = stack_->frameMonitor();
        // Bounded: at most a few ring-fulls per display frame, so a flood cannot stall the GUI.
        for (int pass = 0; pass < 16; ++pass) {
            const std::size_t n = ring.popBatch(drainBuffer_.data(), drainBuffer_.size());
            model_->addRecords(drainBuffer_.data(), n);
            if (n < drainBuffer_.size()) break;
        }
    }
    updateEmcy(s); // the history keeps every EMCY, shown or not
    // Hidden (the engineer's dock closed, or behind another tab): the ring is drained and the
    // EMCYs kept, the tables and texts wait for the panel to be shown (showEvent).
    latest_ = s;
    figuresPending_ = !isVisible();
    if (!figuresPending_) showFigures(s);
}

void DiagnosticsPanel::showEvent(QShowEvent* event)
{
    QWidget::showEvent(event);
    if (figuresPending_) showFigures(latest_);
    figuresPending_ = false;
}

void DiagnosticsPanel::showFigures(const ControlSnapshot& s)
{
    if (stack_) {
        can::FrameMonitorRing& ring = stack_->frameMonitor();
        model_->refresh();
        monitorLabel_->setText(tr("%1 identifiers, %2 frames seen; %3 monitor records lost (ring full)")
                                   .arg(model_->rowCount())
                                   .arg(model_->recordsSeen())
                                   .arg(ring.overflowCount()));
    } else {
        monitorLabel_->setText(tr("no frame monitor on this backend"));
    }
    updateBuses(s);
    updateNodes(s);
    histogram_->setBins(s.loop.periodErrorBins, s.loop.computeTimeBins);
    const LoopStatsSummary& l = s.loop;
    loopLabel_->setText(tr("%1 cycles; period error p50 %2 us, p99 %3 us, max %4 us; compute time p99 %5 us; "
                           "%6 deadline misses, %7 skipped periods")
                            .arg(l.cycles)
                            .arg(l.periodError.p50 * 1e6, 0, 'f', 1)
                            .arg(l.periodError.p99 * 1e6, 0, 'f', 1)
                            .arg(l.periodError.max * 1e6, 0, 'f', 1)
                            .arg(l.computeTime.p99 * 1e6, 0, 'f', 1)
                            .arg(l.deadlineMisses)
                            .arg(l.skippedPeriods));
    updateTraceControls();
}

void DiagnosticsPanel::updateBuses(const ControlSnapshot& s)
{
    const RigDiagnostics& d = s.rig;
    const int n = std::min<int>(d.busCount, static_cast<int>(d.buses.size()));
    if (buses_->rowCount() != n) buses_->setRowCount(n);
    for (int i = 0; i < n; ++i) {
        const BusDiagnostics& b = d.buses[static_cast<std::size_t>(i)];
        const auto state = static_cast<can::BusState>(b.state);
        setCell(buses_, i, 0, QString::fromLatin1(b.name));
        setCell(buses_, i, 1, QStringLiteral("%1 %").arg(b.load * 100, 0, 'f', 1),
                b.load > can::kMaxBusLoad ? kBad : QColor());
        setCell(buses_, i, 2, QString::number(b.framesIn));
        setCell(buses_, i, 3, QString::number(b.framesOut));
        setCell(buses_, i, 4, QString::number(b.sendFailures), b.sendFailures ? kWarn : QColor());
        setCell(buses_, i, 5, QString::number(b.errorFrames), b.errorFrames ? kWarn : QColor());
        setCell(buses_, i, 6, errorClassNames(b.errorClasses));
        setCell(buses_, i, 7, QString::number(b.kernelDrops), b.kernelDrops ? kWarn : QColor());
        setCell(buses_, i, 8, QString::fromLatin1(can::toString(state)),
                state == can::BusState::BusOff        ? kBad
                : state != can::BusState::ErrorActive ? kWarn
                                                      : QColor());
    }
    decoderLabel_->setText(tr("CANopen decoder: %1 malformed frames discarded; SDO: %2 aborts, %3 timeouts; "
                              "%4 EMCY frames")
                               .arg(d.malformedFrames)
                               .arg(d.sdoAborts)
                               .arg(d.sdoTimeouts)
                               .arg(d.emcyTotal));
}

void DiagnosticsPanel::updateNodes(const ControlSnapshot& s)
{
    for (std::size_t i = 0; i < kRigNodeCount; ++i) {
        const NodeHealth& h = s.nodes[i];
        const int r = static_cast<int>(i);
        setCell(nodes_, r, 1, QString::fromLatin1(toString(h.nmt)), h.nmt == NmtState::Operational ? QColor() : kWarn);
        setCell(nodes_, r, 2, QString::fromLatin1(toString(h.drive)), h.drive == DriveState::Fault ? kBad : QColor());
        setCell(nodes_, r, 3, QString::number(h.heartbeatAge * 1e3, 'f', 1), h.heartbeatOk ? QColor() : kBad);
        setCell(nodes_, r, 4, QString::number(h.pdoAge * 1e3, 'f', 1), h.pdoStale ? kBad : QColor());
        setCell(nodes_, r, 5, QString::number(h.emcyCount));
        setCell(nodes_, r, 6,
                h.lastEmcyCode ? QStringLiteral("0x%1 %2")
                                     .arg(h.lastEmcyCode, 4, 16, QLatin1Char('0'))
                                     .arg(QString::fromLatin1(canopen::describeEmcy(h.lastEmcyCode)))
                               : QString(),
                h.lastEmcyCode ? kWarn : QColor());
    }
}

void DiagnosticsPanel::updateEmcy(const ControlSnapshot& s)
{
    const RigDiagnostics& d = s.rig;
    if (d.emcyTotal <= emcySeen_) return;
    const std::uint64_t fresh = d.emcyTotal - emcySeen_;
    const std::size_t shown = static_cast<std::size_t>(std::min<std::uint64_t>(fresh, d.emcyCount));
    if (fresh > shown) {
        auto* gap = new QTreeWidgetItem(emcy_, {QString(), QString(), QString(),
                                                tr("%1 EMCY messages arrived between two displays and are not "
                                                   "shown (see the trace)")
                                                    .arg(fresh - shown)});
        gap->setForeground(3, QBrush(kWarn));
    }
    for (std::size_t k = d.emcyCount - shown; k < d.emcyCount; ++k) {
        const EmcyDiagnostics& e = d.emcy[k];
        QString node = QStringLiteral("0x%1").arg(e.nodeId, 2, 16, QLatin1Char('0'));
        if (stack_)
            for (const auto& n : stack_->layout().nodes)
                if (n.id == e.nodeId && n.bus == e.bus) node = QString::fromStdString(n.name);
        QString vendor;
        for (auto v : e.vendor)
            vendor += QStringLiteral("%1 ").arg(v, 2, 16, QLatin1Char('0')).toUpper();
        auto* item = new QTreeWidgetItem(
            emcy_, {QString::number(e.time, 'f', 3), node,
                    QStringLiteral("0x%1").arg(e.errorCode, 4, 16, QLatin1Char('0')).toUpper(),
                    e.errorCode ? QString::fromLatin1(canopen::describeEmcy(e.errorCode)) : tr("error reset"),
                    QStringLiteral("0x%1").arg(e.errorRegister, 2, 16, QLatin1Char('0')).toUpper(), vendor.trimmed()});
        if (e.errorCode) item->setForeground(3, QBrush(kWarn));
    }
    while (static_cast<std::size_t>(emcy_->topLevelItemCount()) > kMaxEmcyRows)
        delete emcy_->takeTopLevelItem(0);
    emcy_->scrollToBottom();
    emcySeen_ = d.emcyTotal;
}

bool DiagnosticsPanel::startTrace(const QString& path)
{
    traceError_.clear();
    if (!stack_) {
        traceError_ = tr("no rig stack to trace");
    } else if (path.trimmed().isEmpty()) {
        traceError_ = tr("give the trace a file name");
    } else if (const Status started = stack_->startTrace(absoluteTracePath(path, traceFolder_).toStdString());
               !started.ok()) {
        traceError_ = QString::fromStdString(started.error().message());
    }
    updateTraceControls();
    return traceError_.isEmpty();
}

void DiagnosticsPanel::stopTrace()
{
    if (stack_) stack_->stopTrace();
    updateTraceControls();
}

void DiagnosticsPanel::toggleTrace()
{
    if (stack_ && stack_->traceStatus().armed)
        stopTrace();
    else
        startTrace();
}

QString DiagnosticsPanel::traceStatusText() const
{
    if (!traceError_.isEmpty()) return tr("Cannot trace: %1").arg(traceError_);
    if (!stack_) return tr("No rig stack: nothing to trace.");
    const rig::TraceStatus t = stack_->traceStatus();
    if (t.files.empty()) return tr("Not tracing.");
    QStringList files;
    for (const auto& f : t.files)
        files << QString::fromStdString(f);
    QString text = (t.armed ? tr("Tracing to %1: %2 frames written") : tr("Trace stopped; %1: %2 frames written"))
                       .arg(files.join(QStringLiteral(", ")))
                       .arg(t.written);
    if (t.overflow) text += tr("; %1 entries lost (trace ring full)").arg(t.overflow);
    if (t.writeErrors) text += tr("; %1 write errors").arg(t.writeErrors);
    return text;
}

void DiagnosticsPanel::updateTraceControls()
{
    const bool armed = stack_ && stack_->traceStatus().armed;
    traceButton_->setEnabled(stack_ != nullptr);
    traceButton_->setText(armed ? tr("Stop trace") : tr("Start trace"));
    traceChoose_->setEnabled(!armed);
    traceLabel_->setText(traceStatusText());
    traceLabel_->setStyleSheet(traceError_.isEmpty() ? QString() : QStringLiteral("color: #c81e1e;"));
}

} // namespace ns::ui
