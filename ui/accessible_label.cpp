#include "ui/accessible_label.hpp"

#include <QLabel>
#include <QTextDocument>

namespace ns::ui {

AccessibleLabel::AccessibleLabel(QLabel* label) : QAccessibleWidget(label, QAccessible::StaticText) {}

QLabel* AccessibleLabel::label() const
{
    return static_cast<QLabel*>(widget());
}

void* AccessibleLabel::interface_cast(QAccessible::InterfaceType t)
{
    if (t == QAccessible::TextInterface) return static_cast<QAccessibleTextInterface*>(this);
    return QAccessibleWidget::interface_cast(t);
}

QString AccessibleLabel::shownText() const
{
    const QString raw = label()->text();
    const bool rich =
        label()->textFormat() == Qt::RichText || (label()->textFormat() == Qt::AutoText && Qt::mightBeRichText(raw));
    if (!rich) return raw;
    QTextDocument doc;
    doc.setHtml(raw);
    return doc.toPlainText();
}

QString AccessibleLabel::text(QAccessible::Text t) const
{
    if (t == QAccessible::Name) {
        const QString name = widget()->accessibleName();
        return name.isEmpty() ? shownText() : name;
    }
    return QAccessibleWidget::text(t);
}

void AccessibleLabel::selection(int, int* startOffset, int* endOffset) const
{
    *startOffset = 0;
    *endOffset = 0;
}

QString AccessibleLabel::text(int startOffset, int endOffset) const
{
    const QString s = shownText();
    if (endOffset < 0 || endOffset > s.size()) endOffset = static_cast<int>(s.size());
    if (startOffset < 0) startOffset = 0;
    if (startOffset >= endOffset) return {};
    return s.mid(startOffset, endOffset - startOffset);
}

int AccessibleLabel::characterCount() const
{
    return static_cast<int>(shownText().size());
}

QString AccessibleLabel::attributes(int, int* startOffset, int* endOffset) const
{
    *startOffset = 0;
    *endOffset = characterCount();
    return {};
}

namespace {

QAccessibleInterface* labelFactory(const QString& className, QObject* object)
{
    if (className == QLatin1String("QLabel") && object && object->isWidgetType())
        return new AccessibleLabel(static_cast<QLabel*>(object));
    return nullptr;
}

} // namespace

void installAccessibleLabels()
{
    static bool installed = false;
    if (installed) return;
    installed = true;
    QAccessible::installFactory(labelFactory);
}

} // namespace ns::ui
