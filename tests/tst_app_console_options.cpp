// needlesteer-console's command line (app/console/console_options): one struct from one function;
// a bad value is refused naming the option, the value and why; the modes and their conflicts.
#include "app/console/console_options.hpp"

#include <QtTest>

using namespace ns::app;

namespace {

ConsoleOptionsResult parse(QStringList args)
{
    args.prepend(QStringLiteral("needlesteer-console"));
    return parseConsoleOptions(args);
}

bool contains(const std::string& text, const char* part)
{
    return text.find(part) != std::string::npos;
}

} // namespace

class TestConsoleOptions : public QObject {
    Q_OBJECT
private slots:
    void defaultsAreLiveOnTheSimulatedRigRecorded()
    {
        const ConsoleOptionsResult r = parse({});
        QVERIFY(r.error.empty());
        QVERIFY(r.options);
        QVERIFY(r.options->mode == ConsoleMode::Live);
        QVERIFY(r.options->canInterfaces.empty());
        QVERIFY(r.options->record);
        QVERIFY(!r.options->engineer);
        QVERIFY(!r.options->quitAfter);
        QCOMPARE(r.options->replaySpeed, 1.0);
    }
    void valuesAreRead()
    {
        const ConsoleOptionsResult r =
            parse({"--script", "align-insert", "--quit-after", "6.5", "--screenshot", "s.png", "--role", "engineer",
                   "--pin-file", "pin.txt", "--no-record", "--trace", "t.log", "--config", "c.json", "--smooth"});
        QVERIFY2(r.options, r.error.c_str());
        const ConsoleOptions& o = *r.options;
        QCOMPARE(o.script, std::string("align-insert"));
        QCOMPARE(*o.quitAfter, 6.5);
        QCOMPARE(o.screenshot, std::string("s.png"));
        QVERIFY(o.engineer);
        QCOMPARE(*o.pinFile, std::string("pin.txt"));
        QVERIFY(!o.record);
        QCOMPARE(o.tracePath, std::string("t.log"));
        QCOMPARE(o.configPath, std::string("c.json"));
        QVERIFY(o.smooth);
    }
    void modes()
    {
        QVERIFY(parse({"--demo", "--demo-time", "12"}).options->mode == ConsoleMode::Demo);
        QCOMPARE(parse({"--demo", "--demo-time", "12"}).options->demoTime, 12.0);
        const ConsoleOptionsResult r = parse({"--replay", "a.nss", "--replay-at", "3", "--replay-speed", "2"});
        QVERIFY2(r.options, r.error.c_str());
        QVERIFY(r.options->mode == ConsoleMode::Replay);
        QCOMPARE(r.options->replayFile, std::string("a.nss"));
        QCOMPARE(*r.options->replayAt, 3.0);
        QCOMPARE(r.options->replaySpeed, 2.0);
        const ConsoleOptionsResult can = parse({"--can", "can0,,can1"});
        QVERIFY(can.options->mode == ConsoleMode::Live);
        QCOMPARE(can.options->canInterfaces.size(), std::size_t(2));
    }
    void badValuesAreRefusedByName_data()
    {
        QTest::addColumn<QStringList>("args");
        QTest::addColumn<QString>("mustSay");
        QTest::newRow("quit-after text") << QStringList{"--quit-after", "soon"} << "--quit-after";
        QTest::newRow("quit-after negative") << QStringList{"--quit-after", "-1"} << "'-1'";
        QTest::newRow("measure-fps comma") << QStringList{"--measure-fps", "2,5"} << "--measure-fps";
        QTest::newRow("demo-time") << QStringList{"--demo", "--demo-time", "x"} << "--demo-time";
        QTest::newRow("replay-at") << QStringList{"--replay", "a.nss", "--replay-at", "nan"} << "--replay-at";
        QTest::newRow("replay-speed zero")
            << QStringList{"--replay", "a.nss", "--replay-speed", "0"} << "--replay-speed";
        QTest::newRow("role") << QStringList{"--role", "admin"} << "--role 'admin'";
        QTest::newRow("script") << QStringList{"--script", "dance"} << "--script 'dance'";
        QTest::newRow("can empty") << QStringList{"--can", ","} << "--can needs an interface";
        QTest::newRow("can with script") << QStringList{"--can", "can0", "--script", "align-insert"}
                                         << "not with --can";
        QTest::newRow("replay with demo") << QStringList{"--replay", "a.nss", "--demo"} << "--replay does not go";
    }
    void badValuesAreRefusedByName()
    {
        QFETCH(QStringList, args);
        QFETCH(QString, mustSay);
        const ConsoleOptionsResult r = parse(args);
        QVERIFY(!r.options);
        QCOMPARE(r.exitCode, 2);
        QVERIFY2(contains(r.error, mustSay.toStdString().c_str()), r.error.c_str());
    }
    void unknownOptionsAndHelp()
    {
        const ConsoleOptionsResult r = parse({"--frobnicate"});
        QVERIFY(!r.options);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.error, "frobnicate"), r.error.c_str());
        const ConsoleOptionsResult h = parse({"--help"});
        QVERIFY(!h.options);
        QCOMPARE(h.exitCode, 0);
        QVERIFY(contains(h.help, "--replay-speed"));
    }
    void sessionIsTakenOutBeforeQt()
    {
        std::string a0 = "needlesteer-console", a1 = "--session", a2 = "run.nss", a3 = "--demo", a4 = "--session=b.nss";
        char* argv[] = {a0.data(), a1.data(), a2.data(), a3.data()};
        std::string session;
        std::vector<char*> rest = takeSessionArgument(4, argv, session);
        QCOMPARE(session, std::string("run.nss"));
        QCOMPARE(rest.size(), std::size_t(3));
        QCOMPARE(std::string(rest[1]), std::string("--demo"));
        QVERIFY(rest.back() == nullptr);
        char* argv2[] = {a0.data(), a4.data()};
        rest = takeSessionArgument(2, argv2, session);
        QCOMPARE(session, std::string("b.nss"));
        QCOMPARE(rest.size(), std::size_t(2));
    }
};

QTEST_GUILESS_MAIN(TestConsoleOptions)
#include "tst_app_console_options.moc"
