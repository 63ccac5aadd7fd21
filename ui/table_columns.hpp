#pragma once
// Column widths for tables refreshed at display rate (the status and diagnostics panels).
#include <QStringList>
#include <vector>

class QTableWidget;

namespace ns::ui {

/// Sets each column of `table` once to the width its header label or the widest of `widest[c]`
/// needs (the texts the column can show: every state name, the largest counter), and the last
/// column to stretch. Instead of QHeaderView::ResizeToContents, which measures every cell of the
/// column again after each change: with the node ages changing four times a second that was a
/// quarter of the idle console's GUI time. Columns beyond `widest` are sized to their header.
void fitColumnsTo(QTableWidget* table, const std::vector<QStringList>& widest);

} // namespace ns::ui
