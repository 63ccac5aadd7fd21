// `needlesteer set-engineer-pin` (the PIN from standard input, stored hashed, the file replaced
// atomically with a .bak, the change in the audit log, short PINs refused) and `check-config`
// now validating every section of the configuration, the engineer entry included.
#include "core/config/config_file.hpp"
#include "core/config/engineer_config.hpp"
#include "support/test_support.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

using namespace ns;
using test::runCli;

class TestCliEngineerPin : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;

    std::string freshCopy(const char* name)
    {
        const std::string path = tmp_.filePath(QString::fromLatin1(name)).toStdString();
        std::ofstream(path) << test::readFile(test::resourcePath("config/default-rig.json"));
        return path;
    }

private slots:
    void storesTheHashNotThePin()
    {
        const std::string path = freshCopy("rig.json");
        const std::string original = test::readFile(path);
        const auto r =
            runCli({"set-engineer-pin", "--config", path, "--operator", "alice", "--iterations", "2000"}, "97531\n");
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        const std::string text = test::readFile(path);
        QVERIFY(text.find("97531") == std::string::npos);
        const auto e = EngineerConfig::fromRoot(parseJsonText(text, path).value()).value();
        QVERIFY(e.has_value());
        QCOMPARE(e->iterations, 2000u);
        QVERIFY(e->verifyPin("97531"));
        QVERIFY(!e->verifyPin("2468"));
        QCOMPARE(test::readFile(path + ".bak"), original);
        // Everything else unchanged.
        Json a = parseJsonText(text, path).value(), b = parseJsonText(original, path).value();
        a.erase("engineer");
        b.erase("engineer");
        QVERIFY(a == b);
        const Json line = Json::parse(test::readFile(auditLogPathFor(path)));
        QCOMPARE(line["who"].get<std::string>(), std::string("alice"));
        QCOMPARE(line["field"].get<std::string>(), std::string("engineer"));
        // That the section changed, never the hash (issue 14.11c).
        QVERIFY(line["secret"].get<bool>() && !line.contains("new") && !line.contains("old"));
        QVERIFY(test::readFile(auditLogPathFor(path)).find(toHex(e->pinHash)) == std::string::npos);
        QVERIFY(test::readFile(auditLogPathFor(path)).find("97531") == std::string::npos);
        // The written file passes check-config.
        QCOMPARE(runCli({"check-config", "--config", path}).exitCode, 0);
    }

    void shortOrNonDigitPinRefused()
    {
        const std::string path = freshCopy("short.json");
        const std::string original = test::readFile(path);
        for (const char* pin : {"123\n", "12a45\n", "\n"}) {
            const auto r = runCli({"set-engineer-pin", "--config", path}, pin);
            QCOMPARE(r.exitCode, 1);
            QVERIFY2(r.err.find("refused") != std::string::npos, r.err.c_str());
        }
        QCOMPARE(runCli({"set-engineer-pin", "--config", path}, "").exitCode, 2); // no input at all
        QCOMPARE(runCli({"set-engineer-pin"}, "1234\n").exitCode, 2);             // --config required
        QCOMPARE(test::readFile(path), original);
        QVERIFY(!QFile::exists(QString::fromStdString(path + ".bak")));
        QVERIFY(!QFile::exists(QString::fromStdString(auditLogPathFor(path))));
    }

    void checkConfigValidatesEverySection()
    {
        Json root = parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value();
        root["engineer"]["iterations"] = 5;
        const std::string a = tmp_.filePath("bad-engineer.json").toStdString();
        std::ofstream(a) << root.dump(2);
        auto r = runCli({"check-config", "--config", a, "--json"});
        QCOMPARE(r.exitCode, 1);
        QCOMPARE(Json::parse(r.out)["error"]["field"].get<std::string>(), std::string("engineer.iterations"));

        root = parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default").value();
        root["master"]["chains"][3]["encoder_direction"] = 0;
        const std::string b = tmp_.filePath("bad-master.json").toStdString();
        std::ofstream(b) << root.dump(2);
        r = runCli({"check-config", "--config", b, "--json"});
        QCOMPARE(r.exitCode, 1);
        QCOMPARE(Json::parse(r.out)["error"]["field"].get<std::string>(),
                 std::string("master.chains[3].encoder_direction"));
    }
};

QTEST_GUILESS_MAIN(TestCliEngineerPin)
#include "tst_cli_engineer_pin.moc"
