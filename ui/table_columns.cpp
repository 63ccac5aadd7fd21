#include "ui/table_columns.hpp"

#include <QFontMetrics>
#include <QHeaderView>
#include <QStyle>
#include <QTableWidget>
#include <algorithm>

namespace ns::ui {

void fitColumnsTo(QTableWidget* table, const std::vector<QStringList>& widest)
{
    table->ensurePolished();
    QHeaderView* header = table->horizontalHeader();
    header->setSectionResizeMode(QHeaderView::Interactive);
    header->setStretchLastSection(true);
    const QFontMetrics metrics(table->font());
    // The item's text margins (QCommonStyle: the focus frame's margin plus one, on each side), the
    // grid line and a little air.
    const int margin = 2 * (table->style()->pixelMetric(QStyle::PM_FocusFrameHMargin, nullptr, table) + 1) + 8;
    for (int c = 0; c < table->columnCount(); ++c) {
        int width = header->sectionSizeHint(c);
        if (c < static_cast<int>(widest.size()))
            for (const QString& text : widest[static_cast<std::size_t>(c)])
                width = std::max(width, metrics.horizontalAdvance(text) + margin);
        header->resizeSection(c, width);
    }
}

} // namespace ns::ui
