// The batch kinematics commands' number input against hostile lines (issue 16): a NUL inside a
// token, hex, a decimal comma, values just beyond a limit, overflow/underflow/subnormal, and
// huge or terminal-driving tokens. Every refusal names line and field and quotes a short,
// escaped excerpt; what is accepted is read exactly as written.
#include "support/test_support.hpp"

#include <QtTest>

using namespace ns;
using test::runCli;

namespace {

bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}

test::ProcessResult masterIk(const std::string& line)
{
    return runCli({"master-ik"}, line + "\n", 30000);
}

} // namespace

class TestCliNumbers : public QObject {
    Q_OBJECT
private slots:
    void plainInputStillWorks()
    {
        const auto r = masterIk("0 0 0");
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QVERIFY(contains(r.out, "phi_deg"));
        // Comma-separated with a blank, and a leading '+', as before.
        QVERIFY2(masterIk("0, 0, +0").exitCode == 0, masterIk("0, 0, +0").err.c_str());
        QVERIFY(masterIk("1e-3 -2.5E1 0").exitCode == 0);
    }

    void nulInsideATokenRefused()
    {
        const auto r = masterIk(std::string("10\0", 3) + "5 0 0");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "line 1") && contains(r.err, "field 1") && contains(r.err, "NUL"), r.err.c_str());
    }

    void hexRefused()
    {
        for (const char* t : {"0x10 0 0", "0x1p3 0 0", "-0X2 0 0"}) {
            const auto r = masterIk(t);
            QCOMPARE(r.exitCode, 2);
            QVERIFY2(contains(r.err, "hexadecimal"), r.err.c_str());
        }
    }

    void decimalCommaRefused()
    {
        const auto r = masterIk("10,5 0 0");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "'10,5'") && contains(r.err, "comma between digits"), r.err.c_str());
        QVERIFY(r.out.empty());
    }

    void justBeyondTheLimitSaysTheValue()
    {
        const auto r = masterIk("360.0000000001 0 0");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.err, "value 360.0000000001 out of range"), r.err.c_str());
        const auto s = runCli({"slave-ik"}, "0 0 0 1000.5\n", 30000);
        QCOMPARE(s.exitCode, 2);
        QVERIFY2(contains(s.err, "1000.5"), s.err.c_str());
    }

    void overflowUnderflowSubnormalSayWhich()
    {
        auto r = masterIk("1e309 0 0");
        QVERIFY2(r.exitCode == 2 && contains(r.err, "too large for a double"), r.err.c_str());
        r = masterIk("1e-400 0 0");
        QVERIFY2(r.exitCode == 2 && contains(r.err, "too small for a double"), r.err.c_str());
        r = masterIk("4e-320 0 0");
        QVERIFY2(r.exitCode == 2 && contains(r.err, "too small for a double"), r.err.c_str());
        r = masterIk("nan 0 0");
        QVERIFY2(r.exitCode == 2 && contains(r.err, "not finite"), r.err.c_str());
    }

    void hugeAndEscapeTokensAreQuotedShort()
    {
        const std::string huge(1 << 20, '7');
        auto r = masterIk(huge + "x 0 0");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.size() < 300, std::to_string(r.err.size()).c_str());
        r = masterIk("\x1b[2J\x1b]0;owned\x07 0 0");
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(r.err.find('\x1b') == std::string::npos && r.err.find('\x07') == std::string::npos, r.err.c_str());
        QVERIFY2(contains(r.err, "\\x1B"), r.err.c_str());
    }
};

QTEST_GUILESS_MAIN(TestCliNumbers)
#include "tst_cli_numbers.moc"
