#pragma once
// The frame monitor's table, like cansniffer: one row per (bus, identifier, direction), with the
// frame count, its rate, the last data in hex, the time since it was last seen and its decoded
// meaning (rig::decodeFrame). Fed with the MonitorRecords the GUI drains from the loop's frame
// monitor ring; decoding is done at refresh() for the rows that changed, so 20 000 frames/s cost
// one counter update each. GUI thread only.
#include "hardware/can/monitor_transport.hpp"
#include "hardware/rig/frame_decoder.hpp"
#include "hardware/rig/rig_layout.hpp"

#include <QAbstractTableModel>
#include <cstdint>
#include <vector>

namespace ns::ui {

class FrameMonitorModel : public QAbstractTableModel {
    Q_OBJECT
public:
    enum Column { Bus, Direction, Id, Count, Rate, Data, Age, Kind, Meaning, ColumnCount };
    static constexpr double kRateWindowS = 1.0; ///< rates are measured over this much bus time

    struct Row {
        std::uint8_t bus = 0;
        std::uint32_t id = 0;
        bool tx = false;
        bool error = false;
        std::uint64_t count = 0;
        std::int64_t lastNs = 0;
        can::MonitorRecord last{};
        double rateHz = 0;
        std::uint64_t windowCount = 0; ///< count at the start of the rate window
        std::int64_t windowStartNs = 0;
        bool dirty = true; ///< new data since the last refresh
        rig::DecodedFrame decoded;
        std::uint64_t malformed = 0;
    };

    explicit FrameMonitorModel(rig::RigLayout layout, QObject* parent = nullptr);

    /// Counts the records into their rows (new rows are inserted in (bus, id, direction) order).
    void addRecords(const can::MonitorRecord* records, std::size_t count);
    /// Recomputes rates and ages at nowNs (the frames' clock; 0: the newest frame seen) and
    /// decodes the rows that changed; emits dataChanged for the table.
    void refresh(std::int64_t nowNs = 0);
    void clear();
    void setLayout(rig::RigLayout layout);

    const std::vector<Row>& rows() const { return rows_; }
    /// Row index of (bus, id, tx[, error frame]), -1 when never seen.
    int find(std::uint8_t bus, std::uint32_t id, bool tx, bool error = false) const;
    std::uint64_t recordsSeen() const { return recordsSeen_; }
    std::int64_t newestNs() const { return newestNs_; }

    int rowCount(const QModelIndex& parent = {}) const override;
    int columnCount(const QModelIndex& parent = {}) const override;
    QVariant data(const QModelIndex& index, int role = Qt::DisplayRole) const override;
    QVariant headerData(int section, Qt::Orientation orientation, int role = Qt::DisplayRole) const override;

    /// "06 00 A0 86 01 00" (the first 8 bytes; "…" when the frame is longer).
    static QString hexData(const can::MonitorRecord& r);
    /// The frame a record describes (payload beyond 8 bytes is not kept).
    static can::CanFrame frameOf(const can::MonitorRecord& r);

private:
    static std::uint64_t keyOf(std::uint8_t bus, std::uint32_t id, bool tx, bool error);
    rig::RigLayout layout_;
    std::vector<Row> rows_;
    std::vector<std::uint64_t> keys_; ///< sorted, parallel to rows_
    std::uint64_t recordsSeen_ = 0;
    std::int64_t newestNs_ = 0;
    std::int64_t nowNs_ = 0;
};

} // namespace ns::ui
