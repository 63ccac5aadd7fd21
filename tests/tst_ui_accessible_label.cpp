// Accessible labels (offscreen): a named QLabel keeps its name and its shown text stays readable
// through the text interface (what a screen reader and tests/person read).
#include "ui/accessible_label.hpp"
#include "ui/virtual_master_dock.hpp"

#include <QAccessible>
#include <QLabel>
#include <QSlider>
#include <QtTest>

using namespace ns::ui;

class TestUiAccessibleLabel : public QObject {
    Q_OBJECT
private slots:
    void initTestCase() { installAccessibleLabels(); }

    void namedLabelKeepsNameAndShowsText()
    {
        QLabel label(QStringLiteral("Tilt right 2.4\u00b0 (error 2.5\u00b0)"));
        label.setAccessibleName(QStringLiteral("Alignment guidance"));
        QAccessibleInterface* a = QAccessible::queryAccessibleInterface(&label);
        QVERIFY(a);
        QCOMPARE(a->text(QAccessible::Name), QStringLiteral("Alignment guidance"));
        QCOMPARE(a->role(), QAccessible::StaticText);
        QAccessibleTextInterface* t = a->textInterface();
        QVERIFY2(t, "a named label must expose its text");
        QCOMPARE(t->text(0, t->characterCount()), label.text());
        QCOMPARE(t->text(0, -1), label.text()); // AT-SPI asks for (0, -1): to the end
        QCOMPARE(t->text(5, 10), label.text().mid(5, 5));
        label.setText(QStringLiteral("Aligned"));
        QCOMPARE(t->text(0, -1), QStringLiteral("Aligned")); // follows the label, no stale copy
    }

    void unnamedLabelIsNamedByItsText()
    {
        QLabel label(QStringLiteral("Ready"));
        QAccessibleInterface* a = QAccessible::queryAccessibleInterface(&label);
        QCOMPARE(a->text(QAccessible::Name), QStringLiteral("Ready"));
    }

    void richTextIsReadAsPlainText()
    {
        QLabel label(QStringLiteral("<b>Refused:</b> out of reach"));
        label.setAccessibleName(QStringLiteral("Notice"));
        QAccessibleTextInterface* t = QAccessible::queryAccessibleInterface(&label)->textInterface();
        QCOMPARE(t->text(0, -1), QStringLiteral("Refused: out of reach"));
    }

    void virtualMasterSlidersAreNamed()
    {
        QWidget window;
        VirtualMasterDock dock(0.05, &window);
        const QStringList names{QStringLiteral("Master tilt x (deg)"), QStringLiteral("Master tilt y (deg)"),
                                QStringLiteral("Master roll z (deg)")};
        for (int i = 0; i < 3; ++i)
            QCOMPARE(QAccessible::queryAccessibleInterface(dock.angleSlider(i))->text(QAccessible::Name), names[i]);
        QCOMPARE(QAccessible::queryAccessibleInterface(dock.handleSlider())->text(QAccessible::Name),
                 QStringLiteral("Handle (mm)"));
    }
};

QTEST_MAIN(TestUiAccessibleLabel)
#include "tst_ui_accessible_label.moc"
