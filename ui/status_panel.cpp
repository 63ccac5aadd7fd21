#include "ui/status_panel.hpp"

#include "ui/table_columns.hpp"

#include <QGroupBox>
#include <QHBoxLayout>
#include <QHeaderView>
#include <QLabel>
#include <QProgressBar>
#include <QPushButton>
#include <QTableWidget>
#include <QTreeWidget>
#include <QVBoxLayout>
#include <algorithm>

namespace ns::ui {

namespace {

QString nmtName(NmtState s)
{
    switch (s) {
    case NmtState::Unknown: return StatusPanel::tr("unknown");
    case NmtState::Initialising: return StatusPanel::tr("initialising");
    case NmtState::PreOperational: return StatusPanel::tr("pre-operational");
    case NmtState::Operational: return StatusPanel::tr("operational");
    case NmtState::Stopped: return StatusPanel::tr("stopped");
    }
    return StatusPanel::tr("unknown");
}

QString driveName(DriveState s)
{
    switch (s) {
    case DriveState::Unknown: return StatusPanel::tr("unknown");
    case DriveState::NotReadyToSwitchOn: return StatusPanel::tr("not ready");
    case DriveState::SwitchOnDisabled: return StatusPanel::tr("switch-on disabled");
    case DriveState::ReadyToSwitchOn: return StatusPanel::tr("ready to switch on");
    case DriveState::SwitchedOn: return StatusPanel::tr("switched on");
    case DriveState::OperationEnabled: return StatusPanel::tr("operation enabled");
    case DriveState::QuickStopActive: return StatusPanel::tr("quick stop");
    case DriveState::FaultReactionActive: return StatusPanel::tr("fault reaction");
    case DriveState::Fault: return StatusPanel::tr("FAULT");
    }
    return StatusPanel::tr("unknown");
}

QColor stateColour(SupervisorState s)
{
    switch (s) {
    case SupervisorState::Off:
    case SupervisorState::Booting:
    case SupervisorState::Ready: return {70, 130, 210};
    case SupervisorState::Align:
    case SupervisorState::Insert:
    case SupervisorState::Steer:
    case SupervisorState::Retract: return {46, 160, 80};
    case SupervisorState::Clutch: return {200, 160, 40};
    case SupervisorState::Fault: return {230, 110, 20};
    case SupervisorState::EmergencyStop: return {210, 30, 30};
    }
    return {150, 150, 150};
}

/// Style sheets re-polish the widget on every call: only set one that changed.
void setSheet(QWidget* w, const QString& sheet)
{
    if (w->styleSheet() != sheet) w->setStyleSheet(sheet);
}

QString ms(double seconds)
{
    return QString::number(seconds * 1e3, 'f', seconds < 1e-3 ? 3 : 2);
}

QPushButton* makeEmergencyStop(QWidget* parent)
{
    auto* estop = new QPushButton(StatusPanel::tr("EMERGENCY STOP (Esc)"), parent);
    estop->setObjectName(QStringLiteral("emergencyStop"));
    estop->setMinimumHeight(56);
    estop->setStyleSheet(QStringLiteral(
        "QPushButton#emergencyStop { background-color: #c81e1e; color: white; font-weight: bold; font-size: 15pt;"
        " border: 3px solid #ffd400; border-radius: 6px; }"
        "QPushButton#emergencyStop:pressed { background-color: #8a1010; }"));
    estop->setAccessibleName(StatusPanel::tr("Emergency stop"));
    estop->ensurePolished();
    estop->setMinimumWidth(estop->sizeHint().width()); // never clipped ("EMERGENCY STOP (Esc")
    return estop;
}

/// A row per node (its name in the first column), a column per value.
QTableWidget* makeNodeTable(QWidget* parent)
{
    using P = StatusPanel;
    auto* nodes = new QTableWidget(static_cast<int>(kRigNodeCount), 6, parent);
    nodes->setHorizontalHeaderLabels(
        {P::tr("Node"), P::tr("NMT"), P::tr("Drive"), P::tr("Heartbeat"), P::tr("PDO age (ms)"), P::tr("EMCY")});
    nodes->verticalHeader()->setVisible(false);
    nodes->setEditTriggers(QAbstractItemView::NoEditTriggers);
    nodes->setSelectionMode(QAbstractItemView::NoSelection);
    std::vector<QStringList> widest(6);
    for (int r = 0; r < static_cast<int>(kRigNodeCount); ++r) {
        for (int c = 0; c < 6; ++c)
            nodes->setItem(r, c, new QTableWidgetItem);
        nodes->item(r, 0)->setText(QString::fromLatin1(toString(static_cast<RigNode>(r))));
        widest[0] << nodes->item(r, 0)->text();
    }
    // What the columns can show (StatusPanel::setState): every state name, ages up to ~3 h.
    for (int s = 0; s <= static_cast<int>(NmtState::Stopped); ++s)
        widest[1] << nmtName(static_cast<NmtState>(s));
    widest[1] << P::tr("not recorded");
    for (int s = 0; s <= static_cast<int>(DriveState::Fault); ++s)
        widest[2] << driveName(static_cast<DriveState>(s));
    widest[3] << P::tr("ok (%1 ms)").arg(9999999) << P::tr("LOST (%1 ms)").arg(9999999);
    widest[4] << P::tr("%1 STALE").arg(9999999.9, 0, 'f', 1);
    widest[5] << P::tr("0x%1 (%2)").arg(0xffff, 4, 16).arg(99999);
    fitColumnsTo(nodes, widest);
    return nodes;
}

} // namespace

QString StatusPanel::stateName(SupervisorState s)
{
    switch (s) {
    case SupervisorState::Off: return tr("Off");
    case SupervisorState::Booting: return tr("Booting");
    case SupervisorState::Ready: return tr("Ready");
    case SupervisorState::Align: return tr("Engaged: align");
    case SupervisorState::Insert: return tr("Engaged: insert");
    case SupervisorState::Steer: return tr("Engaged: steer");
    case SupervisorState::Clutch: return tr("Clutch");
    case SupervisorState::Retract: return tr("Retracting");
    case SupervisorState::Fault: return tr("FAULT");
    case SupervisorState::EmergencyStop: return tr("EMERGENCY STOP");
    }
    return tr("Unknown");
}

QString StatusPanel::modeName(SupervisorState s)
{
    switch (s) {
    case SupervisorState::Align: return tr("align (orientation follows the master)");
    case SupervisorState::Insert: return tr("insert (orientation held, depth follows the handle)");
    case SupervisorState::Steer: return tr("steer (pivot about the entry point)");
    case SupervisorState::Clutch: return tr("clutch (slave holds, master free)");
    case SupervisorState::Retract: return tr("retract");
    default: return tr("none");
    }
}

StatusPanel::StatusPanel(QWidget* parent) : QWidget(parent)
{
    auto* layout = new QVBoxLayout(this);
    estop_ = makeEmergencyStop(this);
    connect(estop_, &QPushButton::clicked, this, &StatusPanel::emergencyStopRequested);
    layout->addWidget(estop_);
    layout->addWidget(buildRigBox());
    layout->addWidget(buildFaultBox(), 1);
    layout->addWidget(buildLoopBox());
    layout->addWidget(buildNodeBox(), 2);
    layout->addWidget(buildLinkBox());

    setState(StatusViewState{});
}

QGroupBox* StatusPanel::buildRigBox()
{
    auto* rigBox = new QGroupBox(tr("Rig"), this);
    auto* rigLayout = new QVBoxLayout(rigBox);
    backendLabel_ = new QLabel(rigBox);
    backendLabel_->setWordWrap(true);
    stateLabel_ = new QLabel(rigBox);
    stateLabel_->setAccessibleName(tr("Robot state"));
    stateLabel_->setAlignment(Qt::AlignCenter);
    stateLabel_->setMinimumHeight(28);
    QFont bold = stateLabel_->font();
    bold.setBold(true);
    bold.setPointSizeF(bold.pointSizeF() * 1.15);
    stateLabel_->setFont(bold);
    modeLabel_ = new QLabel(rigBox);
    reasonLabel_ = new QLabel(rigBox);
    reasonLabel_->setWordWrap(true);
    sessionLabel_ = new QLabel(rigBox);
    sessionLabel_->setObjectName(QStringLiteral("sessionLabel"));
    sessionLabel_->setWordWrap(true);
    sessionLabel_->setTextInteractionFlags(Qt::TextSelectableByMouse);
    clearanceLabel_ = new QLabel(rigBox);
    clearanceLabel_->setAccessibleName(tr("Status vessel clearance"));
    rigLayout->addWidget(backendLabel_);
    rigLayout->addWidget(sessionLabel_);
    rigLayout->addWidget(stateLabel_);
    rigLayout->addWidget(modeLabel_);
    rigLayout->addWidget(reasonLabel_);
    rigLayout->addWidget(clearanceLabel_);
    return rigBox;
}

QGroupBox* StatusPanel::buildFaultBox()
{
    auto* faultBox = new QGroupBox(tr("Faults"), this);
    auto* faultLayout = new QVBoxLayout(faultBox);
    faults_ = new QTreeWidget(faultBox);
    faults_->setColumnCount(4);
    faults_->setHeaderLabels({tr("Time (s)"), tr("Fault"), tr("Reason"), tr("To re-arm")});
    faults_->setRootIsDecorated(false);
    faults_->setWordWrap(true);
    faults_->setMinimumHeight(90);
    faults_->header()->setSectionResizeMode(0, QHeaderView::ResizeToContents);
    faults_->header()->setSectionResizeMode(1, QHeaderView::ResizeToContents);
    faultLayout->addWidget(faults_);
    rearmHint_ = new QLabel(faultBox);
    rearmHint_->setWordWrap(true);
    rearm_ = new QPushButton(tr("Re-arm"), faultBox);
    rearm_->setAccessibleName(tr("Re-arm"));
    connect(rearm_, &QPushButton::clicked, this, &StatusPanel::rearmRequested);
    // The stop is latched: releasing it is a deliberate action of its own, before the re-arm.
    release_ = new QPushButton(tr("Release emergency stop"), faultBox);
    release_->setAccessibleName(tr("Release emergency stop"));
    connect(release_, &QPushButton::clicked, this, &StatusPanel::releaseStopRequested);
    auto* rearmButtons = new QHBoxLayout;
    rearmButtons->addWidget(release_);
    rearmButtons->addWidget(rearm_);
    faultLayout->addWidget(rearmHint_);
    faultLayout->addLayout(rearmButtons);
    return faultBox;
}

QGroupBox* StatusPanel::buildLoopBox()
{
    auto* loopBox = new QGroupBox(tr("Real-time loop and buses"), this);
    auto* loopLayout = new QVBoxLayout(loopBox);
    loopLabel_ = new QLabel(loopBox);
    loopLabel_->setWordWrap(true);
    loopLayout->addWidget(loopLabel_);
    busLayout_ = new QVBoxLayout;
    loopLayout->addLayout(busLayout_);
    return loopBox;
}

QGroupBox* StatusPanel::buildNodeBox()
{
    auto* nodeBox = new QGroupBox(tr("Nodes"), this);
    auto* nodeLayout = new QVBoxLayout(nodeBox);
    nodes_ = makeNodeTable(nodeBox);
    nodeLayout->addWidget(nodes_);
    return nodeBox;
}

QGroupBox* StatusPanel::buildLinkBox()
{
    linkBox_ = new QGroupBox(tr("Navigation link (OpenIGTLink)"), this);
    auto* linkLayout = new QVBoxLayout(linkBox_);
    const auto line = [this, linkLayout](const QString& name) {
        auto* label = new QLabel(linkBox_);
        label->setAccessibleName(name);
        label->setWordWrap(true);
        linkLayout->addWidget(label);
        return label;
    };
    linkClients_ = line(tr("Navigation link clients"));
    linkSent_ = line(tr("Navigation link messages sent"));
    linkDropped_ = line(tr("Navigation link messages dropped"));
    linkErrors_ = line(tr("Navigation link protocol errors"));
    return linkBox_;
}

void StatusPanel::showLink(const LinkView& l)
{
    linkBox_->setVisible(l.enabled);
    if (!l.enabled) return;
    linkClients_->setText(tr("%1: %2 client(s) connected").arg(QString::fromStdString(l.address)).arg(l.clients));
    linkSent_->setText(
        tr("Messages sent: %1; plans received: %2, %3 refused").arg(l.sent).arg(l.plansReceived).arg(l.plansRefused));
    linkDropped_->setText(tr("Messages dropped (a client's queue full): %1").arg(l.dropped));
    setSheet(linkDropped_, l.dropped > 0 ? QStringLiteral("color: #b05a00;") : QString());
    linkErrors_->setText(tr("Protocol errors: %1 connection(s) closed (malformed stream), %2 message(s) skipped")
                             .arg(l.protocolClosed)
                             .arg(l.skipped));
}

void StatusPanel::setBuses(const std::vector<BusView>& buses)
{
    while (busRows_.size() < buses.size()) {
        auto* row = new QHBoxLayout;
        auto* label = new QLabel(this);
        auto* bar = new QProgressBar(this);
        bar->setRange(0, 1000);
        bar->setTextVisible(true);
        row->addWidget(label);
        row->addWidget(bar, 1);
        busLayout_->addLayout(row);
        busRows_.emplace_back(label, bar);
    }
    for (std::size_t i = 0; i < busRows_.size(); ++i) {
        auto [label, bar] = busRows_[i];
        const bool used = i < buses.size();
        label->setVisible(used);
        bar->setVisible(used);
        if (!used) continue;
        const BusView& b = buses[i];
        label->setText(b.busOff ? tr("%1: BUS OFF").arg(QString::fromStdString(b.name))
                                : tr("%1 bus").arg(QString::fromStdString(b.name)));
        setSheet(label, b.busOff ? QStringLiteral("color: #c81e1e; font-weight: bold;") : QString());
        // QProgressBar::setValue repaints at once (synchronously, flushing the window's pending paints): the
        // measured loads are shown every kAgeIntervalMs like the node table's ages (bus-off, in
        // the label, at once; a new bar, still empty at -1, at once).
        if (!liveFiguresDue_ && bar->value() >= 0) continue;
        const int value = static_cast<int>(std::clamp(b.load, 0.0, 1.0) * 1000);
        const QString format = b.errorFrames > 0
                                   ? tr("%1 % load, %2 error frames").arg(b.load * 100, 0, 'f', 1).arg(b.errorFrames)
                                   : tr("%1 % load").arg(b.load * 100, 0, 'f', 1);
        if (bar->value() != value) bar->setValue(value);
        if (bar->format() != format) bar->setFormat(format);
    }
}

void StatusPanel::showFaults(const std::vector<FaultView>& faults)
{
    faults_->clear();
    if (faults.empty()) {
        auto* item = new QTreeWidgetItem(faults_, {QString(), tr("No faults"), QString(), QString()});
        item->setForeground(1, QBrush(QColor(110, 115, 125)));
    }
    for (const FaultView& f : faults) {
        auto* item = new QTreeWidgetItem(faults_, {QString::number(f.time, 'f', 3), QString::fromStdString(f.name),
                                                   QString::fromStdString(f.reason), QString::fromStdString(f.remedy)});
        const QColor colour = f.active ? QColor(200, 30, 30) : f.latched ? QColor(200, 110, 20) : QColor(110, 115, 125);
        for (int col = 0; col < 4; ++col) {
            item->setForeground(col, QBrush(colour));
            item->setToolTip(col, QString::fromStdString(f.reason + "\n" + f.remedy));
        }
        QFont font = faults_->font();
        font.setBold(f.active);
        item->setFont(1, font);
    }
}

void StatusPanel::showLoop(const LoopView& l)
{
    // The figures change every poll and each new text lays the label out again: shown with the
    // live figures (kAgeIntervalMs), a new deadline miss or dropped sample at once.
    const bool news = l.deadlineMisses != shownLoop_.deadlineMisses || l.samplesDropped != shownLoop_.samplesDropped;
    if (!liveFiguresDue_ && !news && !loopLabel_->text().isEmpty()) return;
    shownLoop_ = l;
    QString loop = tr("Loop %1 Hz; period error median %2 ms, p99 %3 ms, max %4 ms")
                       .arg(l.rateHz, 0, 'f', 1)
                       .arg(ms(l.periodErrorMedian), ms(l.periodErrorP99), ms(l.periodErrorMax));
    if (l.timerBaselineP99 > 0) loop += tr(" (bare timer p99 %1 ms)").arg(ms(l.timerBaselineP99));
    loop += tr("; compute p99 %1 ms; deadline misses %2; dropped samples %3")
                .arg(ms(l.computeTimeP99))
                .arg(l.deadlineMisses)
                .arg(l.samplesDropped);
    loopLabel_->setText(loop);
    setSheet(loopLabel_, l.samplesDropped > 0 || l.deadlineMisses > 0 ? QStringLiteral("color: #b05a00;") : QString());
}

void StatusPanel::setState(const StatusViewState& state)
{
    // The fault list is rebuilt only when it changed (this runs at display rate).
    const bool faultsChanged = !faultsShown_ || state.faults != state_.faults;
    faultsShown_ = true;
    state_ = state;
    backendLabel_->setText(state.backend.empty() ? tr("Backend: none")
                                                 : tr("Backend: %1").arg(QString::fromStdString(state.backend)));
    sessionLabel_->setText(QString::fromStdString(state.session));
    sessionLabel_->setVisible(!state.session.empty());
    stateLabel_->setText(tr("Rig state: %1").arg(stateName(state.state)));
    const QColor c = stateColour(state.state);
    setSheet(stateLabel_,
             QStringLiteral("background-color: %1; color: white; border-radius: 4px; padding: 3px;").arg(c.name()));
    modeLabel_->setText(tr("Mode: %1").arg(modeName(state.state)));
    reasonLabel_->setText(state.stateReason.empty() ? QString()
                                                    : tr("Reason: %1").arg(QString::fromStdString(state.stateReason)));
    reasonLabel_->setVisible(!state.stateReason.empty());
    // The breach monitor's distance, as in the Now panel (orange while warned or held).
    clearanceLabel_->setText(QString::fromStdString(state.clearance));
    clearanceLabel_->setVisible(!state.clearance.empty());
    setSheet(clearanceLabel_, state.clearanceAlert ? QStringLiteral("color: #b05a00; font-weight: bold;") : QString());

    if (faultsChanged) showFaults(state.faults);
    rearmHint_->setText(QString::fromStdString(state.rearmHint));
    rearmHint_->setVisible(!state.rearmHint.empty());
    rearm_->setEnabled(state.rearmAllowed);
    release_->setEnabled(state.releaseAllowed);

    liveFiguresDue_ = !agesShown_.isValid() || agesShown_.elapsed() >= kAgeIntervalMs;
    if (liveFiguresDue_) agesShown_.start();
    showLoop(state.loop);
    setBuses(state.buses);
    showLink(state.link);

    const bool agesDue = liveFiguresDue_;
    for (int r = 0; r < static_cast<int>(kRigNodeCount); ++r) {
        if (!state.nodesKnown) { // a replay: sessions do not record node health
            for (int c = 1; c < 6; ++c) {
                nodes_->item(r, c)->setText(c == 1 ? tr("not recorded") : QStringLiteral("\u2014"));
                nodes_->item(r, c)->setBackground(QBrush());
            }
            continue;
        }
        const NodeHealth& n = state.nodes[static_cast<std::size_t>(r)];
        const bool isSensor = static_cast<RigNode>(r) == RigNode::ForceSensor;
        nodes_->item(r, 1)->setText(nmtName(n.nmt));
        nodes_->item(r, 2)->setText(isSensor && n.drive == DriveState::Unknown ? QStringLiteral("\u2014")
                                                                               : driveName(n.drive));
        const std::uint32_t flags = 1u | (n.heartbeatOk ? 2u : 0u) | (n.pdoStale ? 4u : 0u) |
                                    (static_cast<std::uint32_t>(n.nmt) << 8) |
                                    (static_cast<std::uint32_t>(n.drive) << 16);
        if (agesDue || flags != shownNodeFlags_[static_cast<std::size_t>(r)]) {
            shownNodeFlags_[static_cast<std::size_t>(r)] = flags;
            nodes_->item(r, 3)->setText(n.heartbeatOk ? tr("ok (%1 ms)").arg(n.heartbeatAge * 1e3, 0, 'f', 0)
                                                      : tr("LOST (%1 ms)").arg(n.heartbeatAge * 1e3, 0, 'f', 0));
            nodes_->item(r, 4)->setText(n.pdoStale ? tr("%1 STALE").arg(n.pdoAge * 1e3, 0, 'f', 1)
                                                   : QString::number(n.pdoAge * 1e3, 'f', 1));
        }
        nodes_->item(r, 5)->setText(
            n.emcyCount == 0 ? QStringLiteral("\u2014")
                             : tr("0x%1 (%2)").arg(n.lastEmcyCode, 4, 16, QLatin1Char('0')).arg(n.emcyCount));
        const bool bad =
            !n.heartbeatOk || n.pdoStale || n.drive == DriveState::Fault || n.drive == DriveState::FaultReactionActive;
        const QBrush background = bad ? QBrush(QColor(253, 222, 218)) : QBrush();
        for (int c = 0; c < 6; ++c)
            nodes_->item(r, c)->setBackground(background);
    }
}

QString StatusPanel::visibleText() const
{
    QStringList parts{estop_->text(),     backendLabel_->text(), sessionLabel_->text(), stateLabel_->text(),
                      modeLabel_->text(), reasonLabel_->text(),  rearmHint_->text(),    loopLabel_->text()};
    if (clearanceLabel_->isVisibleTo(this)) parts << clearanceLabel_->text();
    if (linkBox_->isVisibleTo(this))
        parts << linkClients_->text() << linkSent_->text() << linkDropped_->text() << linkErrors_->text();
    for (int i = 0; i < faults_->topLevelItemCount(); ++i) {
        for (int c = 0; c < faults_->columnCount(); ++c)
            parts << faults_->topLevelItem(i)->text(c);
    }
    for (const auto& [label, bar] : busRows_) {
        if (label->isVisibleTo(this)) parts << label->text() << bar->text();
    }
    for (int r = 0; r < nodes_->rowCount(); ++r) {
        for (int c = 0; c < nodes_->columnCount(); ++c)
            parts << nodes_->item(r, c)->text();
    }
    return parts.join(QLatin1Char('\n'));
}

} // namespace ns::ui
