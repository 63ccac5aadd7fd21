#pragma once
// Readable labels for screen readers and the AT-SPI suite (tests/person). Qt's own accessible
// object of a QLabel reports the accessible name *instead of* the text: a label named
// "Instruction" said "Instruction" and nothing of what it shows. installAccessibleLabels()
// registers a factory (call it after QApplication exists: later factories win) whose QLabel
// object keeps the name and exposes the shown text (plain, rich text converted) through the
// text interface, as screen readers read "name: text".
#include <QAccessibleWidget>

class QLabel;

namespace ns::ui {

class AccessibleLabel : public QAccessibleWidget, public QAccessibleTextInterface {
public:
    explicit AccessibleLabel(QLabel* label);

    void* interface_cast(QAccessible::InterfaceType t) override;
    QString text(QAccessible::Text t) const override;

    // QAccessibleTextInterface: the label's shown text, read-only, no selection.
    void selection(int selectionIndex, int* startOffset, int* endOffset) const override;
    int selectionCount() const override { return 0; }
    void addSelection(int, int) override {}
    void removeSelection(int) override {}
    void setSelection(int, int, int) override {}
    int cursorPosition() const override { return 0; }
    void setCursorPosition(int) override {}
    QString text(int startOffset, int endOffset) const override;
    int characterCount() const override;
    QRect characterRect(int) const override { return {}; }
    int offsetAtPoint(const QPoint&) const override { return -1; }
    void scrollToSubstring(int, int) override {}
    QString attributes(int offset, int* startOffset, int* endOffset) const override;

    /// The text a person sees: rich text as plain text.
    QString shownText() const;

private:
    QLabel* label() const;
};

/// Installs the QLabel factory (once; after QApplication is constructed).
void installAccessibleLabels();

} // namespace ns::ui
