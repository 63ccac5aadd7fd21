#include "ui/frame_monitor_model.hpp"

#include <QBrush>
#include <QColor>
#include <QFontDatabase>
#include <algorithm>

namespace ns::ui {

FrameMonitorModel::FrameMonitorModel(rig::RigLayout layout, QObject* parent)
    : QAbstractTableModel(parent), layout_(std::move(layout))
{
}

void FrameMonitorModel::setLayout(rig::RigLayout layout)
{
    layout_ = std::move(layout);
    clear();
}

std::uint64_t FrameMonitorModel::keyOf(std::uint8_t bus, std::uint32_t id, bool tx, bool error)
{
    return (static_cast<std::uint64_t>(bus) << 40) | (static_cast<std::uint64_t>(error) << 39) |
           (static_cast<std::uint64_t>(id & 0x1FFFFFFF) << 1) | (tx ? 1u : 0u);
}

int FrameMonitorModel::find(std::uint8_t bus, std::uint32_t id, bool tx, bool error) const
{
    const std::uint64_t k = keyOf(bus, id, tx, error);
    const auto it = std::lower_bound(keys_.begin(), keys_.end(), k);
    return it != keys_.end() && *it == k ? static_cast<int>(it - keys_.begin()) : -1;
}

void FrameMonitorModel::addRecords(const can::MonitorRecord* records, std::size_t count)
{
    for (std::size_t i = 0; i < count; ++i) {
        const can::MonitorRecord& r = records[i];
        const bool error = r.flags & can::monitor::kError;
        const std::uint64_t k = keyOf(r.bus, r.id, r.tx(), error);
        auto it = std::lower_bound(keys_.begin(), keys_.end(), k);
        auto pos = static_cast<int>(it - keys_.begin());
        if (it == keys_.end() || *it != k) {
            beginInsertRows({}, pos, pos);
            keys_.insert(it, k);
            Row row;
            row.bus = r.bus;
            row.id = r.id;
            row.tx = r.tx();
            row.error = error;
            row.windowStartNs = r.timestampNs; // the rate counts the frames after this first one
            row.windowCount = 1;
            rows_.insert(rows_.begin() + pos, row);
            endInsertRows();
        }
        Row& row = rows_[static_cast<std::size_t>(pos)];
        ++row.count;
        row.lastNs = r.timestampNs;
        row.last = r;
        row.dirty = true;
        newestNs_ = std::max(newestNs_, r.timestampNs);
        ++recordsSeen_;
    }
}

void FrameMonitorModel::refresh(std::int64_t nowNs)
{
    nowNs_ = nowNs > 0 ? nowNs : newestNs_;
    for (Row& row : rows_) {
        const std::int64_t elapsed = nowNs_ - row.windowStartNs;
        if (elapsed >= static_cast<std::int64_t>(kRateWindowS * 1e9)) {
            row.rateHz = static_cast<double>(row.count - row.windowCount) / (static_cast<double>(elapsed) * 1e-9);
            row.windowCount = row.count;
            row.windowStartNs = nowNs_;
        }
        if (row.dirty) {
            row.decoded = rig::decodeFrame(layout_, row.bus, frameOf(row.last));
            if (row.decoded.malformed) ++row.malformed;
            row.dirty = false;
        }
    }
    if (!rows_.empty()) emit dataChanged(index(0, 0), index(rowCount() - 1, ColumnCount - 1));
}

void FrameMonitorModel::clear()
{
    beginResetModel();
    rows_.clear();
    keys_.clear();
    recordsSeen_ = 0;
    newestNs_ = nowNs_ = 0;
    endResetModel();
}

can::CanFrame FrameMonitorModel::frameOf(const can::MonitorRecord& r)
{
    can::CanFrame f;
    f.id = r.id;
    f.len = r.len;
    f.fd = r.flags & can::monitor::kFd;
    f.brs = r.flags & can::monitor::kBrs;
    f.extended = r.flags & can::monitor::kExtended;
    f.rtr = r.flags & can::monitor::kRtr;
    f.error = r.flags & can::monitor::kError;
    f.timestampNs = r.timestampNs;
    std::copy(r.data.begin(), r.data.end(), f.data.begin());
    return f;
}

QString FrameMonitorModel::hexData(const can::MonitorRecord& r)
{
    if (r.flags & can::monitor::kRtr) return QStringLiteral("remote request");
    QString s;
    const int n = std::min<int>(r.len, 8);
    for (int i = 0; i < n; ++i) {
        if (i) s += QLatin1Char(' ');
        s += QStringLiteral("%1").arg(r.data[static_cast<std::size_t>(i)], 2, 16, QLatin1Char('0')).toUpper();
    }
    if (r.len > 8) s += QStringLiteral(" …");
    return s;
}

int FrameMonitorModel::rowCount(const QModelIndex& parent) const
{
    return parent.isValid() ? 0 : static_cast<int>(rows_.size());
}

int FrameMonitorModel::columnCount(const QModelIndex& parent) const
{
    return parent.isValid() ? 0 : ColumnCount;
}

QVariant FrameMonitorModel::data(const QModelIndex& index, int role) const
{
    if (!index.isValid() || index.row() >= rowCount()) return {};
    const Row& r = rows_[static_cast<std::size_t>(index.row())];
    if (role == Qt::ForegroundRole) {
        if (r.decoded.malformed || r.error) return QBrush(QColor(200, 30, 30));
        if (r.decoded.kind == rig::FrameKind::Emcy) return QBrush(QColor(200, 110, 20));
        return {};
    }
    if (role == Qt::FontRole && (index.column() == Data || index.column() == Id))
        return QFontDatabase::systemFont(QFontDatabase::FixedFont);
    if (role == Qt::TextAlignmentRole && (index.column() == Count || index.column() == Rate || index.column() == Age))
        return QVariant(Qt::AlignRight | Qt::AlignVCenter);
    if (role != Qt::DisplayRole && role != Qt::ToolTipRole) return {};
    switch (index.column()) {
    case Bus:
        return r.bus < layout_.buses.size() ? QString::fromStdString(layout_.buses[r.bus].name)
                                            : QString::number(r.bus);
    case Direction: return r.tx ? QStringLiteral("out") : QStringLiteral("in");
    case Id:
        return r.error ? QStringLiteral("ERR %1").arg(r.id, 3, 16, QLatin1Char('0')).toUpper()
                       : QStringLiteral("%1")
                             .arg(r.id, (r.last.flags & can::monitor::kExtended) ? 8 : 3, 16, QLatin1Char('0'))
                             .toUpper();
    case Count: return QVariant::fromValue<qulonglong>(r.count);
    case Rate: return QString::number(r.rateHz, 'f', r.rateHz < 10 ? 2 : 1);
    case Data: return hexData(r.last);
    case Age: return QString::number(static_cast<double>(nowNs_ - r.lastNs) * 1e-6, 'f', 1);
    case Kind: return QString::fromLatin1(rig::toString(r.decoded.kind));
    case Meaning:
        return QString::fromStdString(r.decoded.what + (r.decoded.meaning.empty() ? "" : ": " + r.decoded.meaning));
    default: return {};
    }
}

QVariant FrameMonitorModel::headerData(int section, Qt::Orientation orientation, int role) const
{
    if (orientation != Qt::Horizontal || role != Qt::DisplayRole) return {};
    switch (section) {
    case Bus: return tr("Bus");
    case Direction: return tr("Dir");
    case Id: return tr("ID");
    case Count: return tr("Count");
    case Rate: return tr("Rate (Hz)");
    case Data: return tr("Last data");
    case Age: return tr("Since (ms)");
    case Kind: return tr("Type");
    case Meaning: return tr("Meaning");
    default: return {};
    }
}

} // namespace ns::ui
