#pragma once
// The status panel: the always-visible EMERGENCY STOP button, the rig state and mode with the
// reason of the last transition (and "Distance to vessel" while the loop has a critical structure), the faults with
// their reasons and what to do to re-arm, the loop's rate and period error, the bus loads, a node health table and,
// while the OpenIGTLink link is on, its counters (clients, messages sent and dropped, protocol errors). Presents a
// StatusViewState; the buttons only emit requests.
#include "ui/view_state.hpp"

#include <QElapsedTimer>
#include <QWidget>
#include <array>

class QGroupBox;
class QLabel;
class QProgressBar;
class QPushButton;
class QTableWidget;
class QTreeWidget;
class QVBoxLayout;

namespace ns::ui {

class StatusPanel : public QWidget {
    Q_OBJECT
public:
    /// The node table's ages and the bus loads are shown at most this often (ms; a flag change at once).
    static constexpr int kAgeIntervalMs = 250;
    explicit StatusPanel(QWidget* parent = nullptr);

    void setState(const StatusViewState& state);
    const StatusViewState& state() const { return state_; }

    /// Translated names used in the panel.
    static QString stateName(SupervisorState s);
    /// The operating mode implied by a supervisor state ("align", "insert", ...; empty if none).
    static QString modeName(SupervisorState s);

    // For tests.
    QPushButton* emergencyStopButton() const { return estop_; }
    QPushButton* rearmButton() const { return rearm_; }
    QPushButton* releaseStopButton() const { return release_; }
    QLabel* stateLabel() const { return stateLabel_; }
    QLabel* modeLabel() const { return modeLabel_; }
    QLabel* reasonLabel() const { return reasonLabel_; }
    QLabel* loopLabel() const { return loopLabel_; }
    QLabel* sessionLabel() const { return sessionLabel_; }
    /// "Distance to vessel: 4.2 mm" while the loop has a critical structure (hidden without).
    QLabel* clearanceLabel() const { return clearanceLabel_; }
    QTreeWidget* faultList() const { return faults_; }
    QTableWidget* nodeTable() const { return nodes_; }
    /// The navigation link's lines (hidden while the link is off): clients, sent, dropped, protocol errors.
    QGroupBox* linkBox() const { return linkBox_; }
    QLabel* linkClientsLabel() const { return linkClients_; }
    QLabel* linkSentLabel() const { return linkSent_; }
    QLabel* linkDroppedLabel() const { return linkDropped_; }
    QLabel* linkErrorsLabel() const { return linkErrors_; }
    /// All visible text of the panel in one string (labels, fault rows, table cells).
    QString visibleText() const;

signals:
    void emergencyStopRequested();
    void rearmRequested();
    void releaseStopRequested();

private:
    /// The group boxes under the emergency stop: the rig's state, the faults (with release and
    /// re-arm), the loop and the buses, the nodes.
    QGroupBox* buildRigBox();
    QGroupBox* buildFaultBox();
    QGroupBox* buildLoopBox();
    QGroupBox* buildNodeBox();
    QGroupBox* buildLinkBox();
    void showLink(const LinkView& link);
    /// The loop line: with the live figures, a new deadline miss or dropped sample at once.
    void showLoop(const LoopView& loop);
    void setBuses(const std::vector<BusView>& buses);
    void showFaults(const std::vector<FaultView>& faults);

    StatusViewState state_;
    QPushButton* estop_ = nullptr;
    QLabel* backendLabel_ = nullptr;
    QLabel* sessionLabel_ = nullptr;
    QLabel* stateLabel_ = nullptr;
    QLabel* modeLabel_ = nullptr;
    QLabel* reasonLabel_ = nullptr;
    QLabel* clearanceLabel_ = nullptr;
    QTreeWidget* faults_ = nullptr;
    QLabel* rearmHint_ = nullptr;
    QPushButton* rearm_ = nullptr;
    QPushButton* release_ = nullptr;
    QLabel* loopLabel_ = nullptr;
    QVBoxLayout* busLayout_ = nullptr;
    std::vector<std::pair<QLabel*, QProgressBar*>> busRows_;
    QTableWidget* nodes_ = nullptr;
    bool faultsShown_ = false;
    // The node table's ages (heartbeat, PDO) change every poll and each change re-measures the
    // table's columns, and a bus bar's new value repaints it at once: those live figures are shown
    // every kAgeIntervalMs, or at once when a node's flags or state or a bus's bus-off change.
    QElapsedTimer agesShown_;
    LoopView shownLoop_{};                                      ///< the loop figures in the loop line
    bool liveFiguresDue_ = true;                                ///< this setState shows the ages and the bus loads
    std::array<std::uint32_t, kRigNodeCount> shownNodeFlags_{}; ///< heartbeat ok, PDO stale, NMT, drive
    QGroupBox* linkBox_ = nullptr;
    QLabel* linkClients_ = nullptr;
    QLabel* linkSent_ = nullptr;
    QLabel* linkDropped_ = nullptr;
    QLabel* linkErrors_ = nullptr;
};

} // namespace ns::ui
