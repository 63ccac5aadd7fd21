// `needlesteer set-engineer-pin` against a hostile file system and file (issues 14.1, 14.7,
// 14.8, 16): deep nesting, an unwritable audit log, a symlink planted at the temporary name, a
// 0600 file, a configuration that is a symlink, a FIFO; and the calibration panel's save path
// (saveConfigWithAudit) keeping the same guarantees.
#include "core/config/config_file.hpp"
#include "core/config/config_secrets.hpp"
#include "core/config/engineer_config.hpp"
#include "support/test_support.hpp"

#include <QDir>
#include <QElapsedTimer>
#include <QTemporaryDir>
#include <QtTest>
#include <algorithm>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

using namespace ns;
using test::runCli;

namespace {

bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}

mode_t modeOf(const std::string& path)
{
    struct stat st {};
    return ::stat(path.c_str(), &st) == 0 ? (st.st_mode & 07777) : 0;
}

bool isSymlink(const std::string& path)
{
    struct stat st {};
    return ::lstat(path.c_str(), &st) == 0 && S_ISLNK(st.st_mode);
}

test::ProcessResult setPin(const std::string& config, const char* pin = "97531\n")
{
    return runCli({"set-engineer-pin", "--config", config, "--operator", "t", "--iterations", "1000"}, pin, 30000);
}

bool pinVerifies(const std::string& path, const char* pin)
{
    const auto e = EngineerConfig::fromRoot(parseJsonText(test::readFile(path), path).value()).value();
    return e && e->verifyPin(pin);
}

} // namespace

class TestCliPinHostile : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;

    std::string freshCopy(const char* name)
    {
        const std::string path = tmp_.filePath(QString::fromLatin1(name)).toStdString();
        std::ofstream(path) << test::readFile(test::resourcePath("config/default-rig.json"));
        return path;
    }

private slots:
    void deepKeyRefusedAndNothingWritten()
    {
        // 14.1 / 16: a key nested 100,000 deep overflowed the stack; 20,000 deep made 800 MB.
        const std::string path = tmp_.filePath("deep.json").toStdString();
        std::string text = test::readFile(test::resourcePath("config/default-rig.json"));
        std::string deep = "\"x\": ";
        for (int i = 0; i < 20000; ++i)
            deep += "{\"a\":";
        deep += "1" + std::string(20000, '}') + ",";
        text.insert(text.find('{') + 1, deep);
        std::ofstream(path) << text;
        const auto r = setPin(path);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "nested more than 64"), r.err.c_str());
        QCOMPARE(test::readFile(path), text);
        QVERIFY(::access((path + ".bak").c_str(), F_OK) != 0);
    }

    void unwritableAuditMeansNoChange()
    {
        // 14.7: the new PIN was in force, unaudited, while the command said "refused".
        const std::string path = freshCopy("audit.json");
        QVERIFY(setPin(path, "2468\n").exitCode == 0);
        const std::string before = test::readFile(path);
        // A directory where the audit log goes: opening it for appending fails even for root.
        const std::string audit = auditLogPathFor(path);
        QVERIFY(::unlink(audit.c_str()) == 0);
        QVERIFY(::mkdir(audit.c_str(), 0700) == 0);
        const auto r = setPin(path, "97531\n");
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "audit.jsonl"), r.err.c_str());
        QCOMPARE(test::readFile(path), before);
        QVERIFY(pinVerifies(path, "2468"));
        QVERIFY(!pinVerifies(path, "97531"));
        ::rmdir(audit.c_str());
    }

    void refusedChangeKeepsTheBackup()
    {
        // 14.7 residual: a change refused because the audit could not be written still replaced
        // FILE.bak by the current file, so the previous backup was lost.
        const std::string path = freshCopy("keepbak.json");
        QVERIFY(setPin(path, "2468\n").exitCode == 0);
        QVERIFY(setPin(path, "1357\n").exitCode == 0);
        const std::string bak = test::readFile(path + ".bak");
        const std::string before = test::readFile(path);
        QVERIFY(bak != before);
        const std::string audit = auditLogPathFor(path);
        QVERIFY(::unlink(audit.c_str()) == 0);
        QVERIFY(::mkdir(audit.c_str(), 0700) == 0);
        const auto r = setPin(path, "97531\n");
        QCOMPARE(r.exitCode, 1);
        QCOMPARE(test::readFile(path), before);
        QCOMPARE(test::readFile(path + ".bak"), bak);
        ::rmdir(audit.c_str());
        // Nothing else was left beside it (the prepared backup and the new text are removed).
        const QStringList left =
            QDir(tmp_.path()).entryList({QStringLiteral(".keepbak.json*")}, QDir::Files | QDir::Hidden | QDir::System);
        QVERIFY2(left.isEmpty(), qPrintable(left.join(QStringLiteral(", "))));
    }

    void auditNamesTheChangeNeverTheSecret()
    {
        // 14.11c: every PIN change wrote the old and new PBKDF2 hash and salt into
        // FILE.audit.jsonl, created 0644 beside a 0600 configuration.
        const std::string path = freshCopy("secret.json");
        QVERIFY(::chmod(path.c_str(), 0600) == 0);
        std::vector<std::string> secrets;
        const auto collect = [&] {
            const auto e = nlohmann::json::parse(test::readFile(path)).at("engineer");
            secrets.push_back(e.at("pin_pbkdf2_sha256").get<std::string>());
            secrets.push_back(e.at("salt_hex").get<std::string>());
        };
        collect();
        QVERIFY(setPin(path, "2468\n").exitCode == 0);
        collect();
        const std::string audit = auditLogPathFor(path);
        QCOMPARE(modeOf(audit), mode_t{0600});
        // An audit log left 0644 by an older version is narrowed to the configuration's mode.
        QVERIFY(::chmod(audit.c_str(), 0644) == 0);
        QVERIFY(setPin(path, "97531\n").exitCode == 0);
        collect();
        QCOMPARE(modeOf(audit), mode_t{0600});
        QCOMPARE(modeOf(path), mode_t{0600});
        const std::string log = test::readFile(audit);
        for (const std::string& secret : secrets)
            QVERIFY2(!contains(log, secret), ("the audit holds " + secret).c_str());
        std::istringstream lines(log);
        std::string line;
        int audited = 0;
        while (std::getline(lines, line)) {
            const auto j = nlohmann::json::parse(line);
            QCOMPARE(j.at("who").get<std::string>(), std::string("t"));
            QVERIFY(!j.at("when").get<std::string>().empty());
            QCOMPARE(j.at("field").get<std::string>(), std::string("engineer"));
            QVERIFY(j.at("secret").get<bool>());
            QVERIFY(!j.contains("old") && !j.contains("new"));
            const auto keys = j.at("changed_keys").get<std::vector<std::string>>();
            QVERIFY(std::find(keys.begin(), keys.end(), "salt_hex") != keys.end());
            ++audited;
        }
        QCOMPARE(audited, 2);
        QVERIFY(isSecretField("engineer.salt_hex") && isSecretField("engineer") && !isSecretField("engineering"));
        QVERIFY(!isSecretField("safety.force_limit_n"));
    }

    void symlinkAtTemporaryNameIsNotFollowed()
    {
        // 14.8: a symlink at FILE.tmp made the command overwrite its target.
        const std::string path = freshCopy("tmp.json");
        const std::string victim = tmp_.filePath("victim.txt").toStdString();
        std::ofstream(victim) << "precious";
        QVERIFY(::symlink(victim.c_str(), (path + ".tmp").c_str()) == 0);
        QVERIFY(::symlink(victim.c_str(), (path + ".bak").c_str()) == 0);
        const auto r = setPin(path);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QCOMPARE(test::readFile(victim), std::string("precious"));
        QVERIFY(!isSymlink(path));
        QVERIFY(pinVerifies(path, "97531"));
    }

    void permissionsAreKept()
    {
        // 14.8: a 0600 configuration came back 0644.
        const std::string path = freshCopy("private.json");
        QVERIFY(::chmod(path.c_str(), 0600) == 0);
        QVERIFY2(setPin(path).exitCode == 0, "set-engineer-pin failed");
        QCOMPARE(modeOf(path), mode_t{0600});
        QCOMPARE(modeOf(path + ".bak"), mode_t{0600});
        QVERIFY(::chmod(path.c_str(), 0640) == 0);
        QVERIFY(setPin(path, "2468\n").exitCode == 0);
        QCOMPARE(modeOf(path), mode_t{0640});
    }

    void symlinkedConfigurationStaysALink()
    {
        // 16: a configuration that is a symlink was replaced by a regular file.
        const std::string real = freshCopy("real.json");
        const std::string link = tmp_.filePath("link.json").toStdString();
        QVERIFY(::symlink(real.c_str(), link.c_str()) == 0);
        const auto r = setPin(link);
        QVERIFY2(r.exitCode == 0, r.err.c_str());
        QVERIFY(isSymlink(link));
        QVERIFY(pinVerifies(real, "97531"));
    }

    void fifoConfigurationRefusedWithoutHanging()
    {
        const std::string fifo = tmp_.filePath("fifo.json").toStdString();
        QVERIFY(::mkfifo(fifo.c_str(), 0600) == 0);
        QElapsedTimer t;
        t.start();
        const auto r = setPin(fifo);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "FIFO"), r.err.c_str());
        QVERIFY(t.elapsed() < 20000);
    }

    void saveWithAuditLeavesNoTemporaryFiles()
    {
        const std::string path = freshCopy("clean.json");
        QVERIFY(saveConfigWithAudit(path, test::readFile(path), {"{\"who\":\"t\"}"}).ok());
        const QStringList left = QDir(tmp_.path()).entryList({".clean.json.tmp*"}, QDir::Hidden | QDir::Files);
        QVERIFY2(left.isEmpty(), qPrintable(left.join(",")));
        // The callback failing leaves the file as it was and no temporary behind.
        const std::string before = test::readFile(path);
        const Status refused = writeFileAtomically(path, "{}", [] { return Status(Error{"audit", "refused"}); });
        QVERIFY(!refused.ok());
        QCOMPARE(refused.error().message(), std::string("audit: refused"));
        QCOMPARE(test::readFile(path), before);
        QVERIFY(QDir(tmp_.path()).entryList({".clean.json.tmp*"}, QDir::Hidden | QDir::Files).isEmpty());
    }

    // The audit was written, then the rename failed (here: the file was replaced by a non-empty
    // directory in between): the failure is reported to the caller's callback with the reason,
    // and the temporary is gone.
    void replaceFailureAfterAuditIsReported()
    {
        const std::string path = freshCopy("renamed.json");
        std::string why;
        bool prepared = false;
        const Status s = writeFileAtomically(
            path, "{}",
            [&] {
                prepared = ::unlink(path.c_str()) == 0 && ::mkdir(path.c_str(), 0700) == 0;
                std::ofstream(path + "/inside") << "x";
                return Status();
            },
            [&](const std::string& reason) { why = reason; });
        QVERIFY(prepared);
        QVERIFY(!s.ok());
        QVERIFY2(contains(s.error().message(), "cannot replace"), s.error().message().c_str());
        QVERIFY2(contains(why, "cannot replace") && contains(why, path), why.c_str());
        QVERIFY(QDir(tmp_.path()).entryList({".renamed.json.tmp*"}, QDir::Hidden | QDir::Files).isEmpty());
        // What saveConfigWithAudit appends then: names the file, how many audited lines it
        // cancels, and why.
        const auto line = nlohmann::json::parse(auditNotAppliedLine(path, 2, why));
        QCOMPARE(line.at("config").get<std::string>(), path);
        QCOMPARE(line.at("not_applied").get<int>(), 2);
        QCOMPARE(line.at("reason").get<std::string>(), why);
    }
};

QTEST_GUILESS_MAIN(TestCliPinHostile)
#include "tst_cli_pin_hostile.moc"
