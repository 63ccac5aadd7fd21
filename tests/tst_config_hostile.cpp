// Hostile configurations (issues 14.1, 14.5, 16): the reader refuses what it cannot trust,
// naming the field path and the reason, and the shipped profiles still load.
//  - nesting beyond kMaxJsonDepth, duplicate keys, numbers that overflow a double;
//  - an unknown key anywhere (a typo such as "saftey" used to drop the section silently);
//  - schema_version missing, "1" or 2; "010" (octal 8 for strtol); 2^64-1 (was "value -1");
//  - a non-number in any numeric field (was [json.exception.type_error.302]);
//  - a directory or a FIFO given as the configuration (was "unexpected end of input" / a hang).
#include "core/config/config_file.hpp"
#include "core/config/config_schema.hpp"
#include "core/config/json_checks.hpp"
#include "hardware/rig/rig_config.hpp"
#include "support/test_support.hpp"

#include <QElapsedTimer>
#include <QTemporaryDir>
#include <QtTest>
#include <cmath>
#include <fstream>
#include <functional>
#include <sys/stat.h>

using namespace ns;

namespace {

std::string errorOf(const std::function<void()>& f)
{
    try {
        f();
    } catch (const ConfigError& e) {
        return e.what();
    } catch (const std::exception& e) {
        return std::string("ESCAPED ") + e.what();
    }
    return {};
}

/// The message of a refused Result or Status ("" when it succeeded).
template <class R> std::string problemOf(const R& r)
{
    return r.ok() ? std::string() : r.error().message();
}

Json shipped(const char* name = "default-rig.json")
{
    const std::string path = test::resourcePath(std::string("config/") + name);
    return parseJsonText(readConfigText(path).value(), path).value();
}

bool contains(const std::string& s, const std::string& part)
{
    return s.find(part) != std::string::npos;
}

/// Every object in the document with its loader-style path ("can.nodes[2]").
void forEachObject(Json& j, const std::string& path, const std::function<void(Json&, const std::string&)>& f)
{
    if (j.is_object()) {
        f(j, path);
        for (auto it = j.begin(); it != j.end(); ++it)
            forEachObject(*it, path.empty() ? it.key() : path + "." + it.key(), f);
    } else if (j.is_array()) {
        for (std::size_t i = 0; i < j.size(); ++i)
            forEachObject(j[i], path + "[" + std::to_string(i) + "]", f);
    }
}

/// Every number in the document with its path.
void forEachNumber(const Json& j, const std::string& path, std::vector<std::string>& out)
{
    if (j.is_number()) out.push_back(path);
    if (j.is_object())
        for (auto it = j.begin(); it != j.end(); ++it)
            forEachNumber(*it, path.empty() ? it.key() : path + "." + it.key(), out);
    if (j.is_array())
        for (std::size_t i = 0; i < j.size(); ++i)
            forEachNumber(j[i], path + "[" + std::to_string(i) + "]", out);
}

/// validateRigConfig's error message ("field: reason"), or empty when the configuration passes.
std::string validationError(const Json& root)
{
    const auto check = rig::validateRigConfig(root);
    return check.ok() ? std::string() : check.error().message();
}

} // namespace

class TestConfigHostile : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;

private slots:
    void shippedProfilesLoad()
    {
        for (const char* name : {"default-rig.json", "classic-can-rig.json"}) {
            const std::string msg = validationError(shipped(name));
            QVERIFY2(msg.empty(), msg.c_str());
        }
    }

    void deepNestingRefusedQuickly()
    {
        // 14.1: an unknown key nested 100,000 deep overflowed the stack in set-engineer-pin.
        const std::size_t depth = 100000;
        std::string text = "{\"schema_version\": 1, \"x\": ";
        for (std::size_t i = 0; i < depth; ++i)
            text += "{\"a\":";
        text += "1";
        text += std::string(depth, '}');
        text += "}";
        QElapsedTimer t;
        t.start();
        const std::string msg = problemOf(parseJsonText(text, "deep.json"));
        QVERIFY2(contains(msg, "nested more than 64 levels") && contains(msg, "deep.json"), msg.c_str());
        QVERIFY2(contains(msg, "x.a.a.a"), msg.c_str()); // where it happened
        QVERIFY(t.elapsed() < 2000);
        // The ordered reader (editing in place) has the same limit.
        QVERIFY(contains(errorOf([&] { (void)parseOrderedJsonText(text, "deep.json"); }), "nested more than"));
        // Arrays count too.
        const std::string arrays = std::string(100, '[') + std::string(100, ']');
        QVERIFY(contains(problemOf(parseJsonText(arrays, "a.json")), "nested more than"));
        // 64 deep is fine.
        const std::string ok = std::string(64, '[') + std::string(64, ']');
        QVERIFY(problemOf(parseJsonText(ok, "ok.json")).empty());
    }

    void duplicateKeyRefused()
    {
        const std::string text = R"({"schema_version": 1, "safety": {"force_limit_n": 1, "force_limit_n": 8}})";
        const std::string msg = problemOf(parseJsonText(text, "dup.json"));
        QVERIFY2(contains(msg, "safety.force_limit_n") && contains(msg, "duplicate key") && contains(msg, "dup.json"),
                 msg.c_str());
        QVERIFY(contains(errorOf([&] { (void)parseOrderedJsonText(text, "dup.json"); }), "duplicate key"));
        // The same key in two different objects is fine.
        QVERIFY(problemOf(parseJsonText(R"({"a": {"k": 1}, "b": {"k": 1}, "c": [{"k": 1}, {"k": 2}]})", "ok.json"))
                    .empty());
    }

    void overflowingNumberNamesTheField()
    {
        const std::string text = R"({"phantom": {"target": {"semi_axes_mm": [1, 1e400, 2]}}})";
        const std::string msg = problemOf(parseJsonText(text, "big.json"));
        QVERIFY2(contains(msg, "phantom.target.semi_axes_mm[1]") && contains(msg, "does not fit a double") &&
                     contains(msg, "big.json") && contains(msg, "line 1"),
                 msg.c_str());
    }

    void syntaxErrorGivesLineAndColumn()
    {
        const std::string msg = problemOf(parseJsonText("{\n  \"a\": 1,\n  \"b\" 2\n}", "syn.json"));
        QVERIFY2(contains(msg, "syn.json") && contains(msg, "line 3") && contains(msg, "(root)") == false, msg.c_str());
        QVERIFY2(contains(msg, "b"), msg.c_str());
    }

    void rawBytesOfASyntaxErrorAreEscaped()
    {
        // Audit A5: the parser's "last read: '...'" put a raw 0xFC (and any control byte) on the terminal.
        const std::string msg = problemOf(parseJsonText("{\"rig_name\": \"NeedleSteer M\xFC\x1B[2J\"}", "latin.json"));
        QVERIFY2(contains(msg, "latin.json") && contains(msg, "\\xFC"), msg.c_str());
        for (const char ch : msg) {
            const auto c = static_cast<unsigned char>(ch);
            QVERIFY2(c >= 0x20 && c < 0x7F, msg.c_str());
        }
    }

    void typoInASectionNameIsRefused()
    {
        // 14.5: "saftey" dropped the whole section (force limit 1 N became the default 8 N).
        Json j = shipped();
        j["saftey"] = j["safety"];
        j.erase("safety");
        const std::string msg = validationError(j);
        QVERIFY2(contains(msg, "saftey") && contains(msg, "unknown key") && contains(msg, "did you mean \"safety\""),
                 msg.c_str());
        // The stack's own loader refuses it too (not only check-config).
        QVERIFY(contains(errorOf([&] { (void)rig::RigLayout::fromJson(j); }), "saftey"));
    }

    void emptyKeyIsNamed()
    {
        // 14/16 (fuzz_config): {"": 1} said "invalid configuration: : unknown key; ..." (a blank
        // field). The empty key is named, at the root, nested, and in the parser's own path.
        const auto fieldOf = [](const Json& j) -> std::string {
            const auto check = rig::validateRigConfig(j);
            return check.ok() ? "(accepted)" : check.error().what;
        };
        QCOMPARE(fieldOf(Json::parse(R"({"": 1})")), std::string("\"\" (an empty key)"));
        QCOMPARE(fieldOf(Json::parse(R"({"sch~em": 1, "": {"x": 1}})")), std::string("\"\" (an empty key)"));
        Json nested = shipped();
        nested["safety"][""] = 1;
        QCOMPARE(fieldOf(nested), std::string("safety.\"\" (an empty key)"));
        const std::string msg = problemOf(parseJsonText(R"({"a": {"": 1, "": 2}})", "dup.json"));
        QVERIFY2(contains(msg, "a.\"\" (an empty key): duplicate key"), msg.c_str());
    }

    void unknownKeyRefusedInEveryObject()
    {
        const Json base = shipped();
        std::vector<std::string> paths;
        Json probe = base;
        forEachObject(probe, "", [&](Json&, const std::string& p) { paths.push_back(p); });
        QVERIFY(paths.size() > 25);
        for (const std::string& target : paths) {
            Json j = base;
            forEachObject(j, "", [&](Json& o, const std::string& p) {
                if (p == target) o["bogus_setting"] = 1;
            });
            const std::string msg = validationError(j);
            const std::string field = target.empty() ? "bogus_setting" : target + ".bogus_setting";
            QVERIFY2(contains(msg, field) && (contains(msg, "unknown key") || contains(msg, "unknown field")),
                     (target + " -> " + msg).c_str());
        }
    }

    void didYouMeanFindsTyposAndUnits()
    {
        QCOMPARE(nearestKey("saftey", {"safety", "force", "loop"}), std::string("safety"));
        QCOMPARE(nearestKey("cutoff_khz", {"cutoff_hz", "scale"}), std::string("cutoff_hz"));
        QCOMPARE(nearestKey("zzzzzzzz", {"safety", "force"}), std::string());
    }

    void schemaVersionMustBeOne()
    {
        for (const Json& bad : {Json(2), Json("1"), Json(1.0), Json(nullptr)}) {
            Json j = shipped();
            j["schema_version"] = bad;
            const std::string msg = validationError(j);
            QVERIFY2(contains(msg, "schema_version"), (bad.dump() + " -> " + msg).c_str());
        }
        Json j = shipped();
        j.erase("schema_version");
        const std::string msg = validationError(j);
        QVERIFY2(contains(msg, "schema_version") && contains(msg, "missing"), msg.c_str());
    }

    void integersAreNeverOctalAndNeverWrap()
    {
        Json j = shipped();
        j["can"]["nodes"][0]["id"] = "010";
        std::string msg = validationError(j);
        QVERIFY2(contains(msg, "can.nodes[0].id") && contains(msg, "leading zero"), msg.c_str());
        j["can"]["nodes"][0]["id"] = std::numeric_limits<std::uint64_t>::max();
        msg = validationError(j);
        QVERIFY2(contains(msg, "can.nodes[0].id") && contains(msg, "18446744073709551615") && !contains(msg, "-1 "),
                 msg.c_str());
        j["can"]["nodes"][0]["id"] = "0x99999999999999999999";
        msg = validationError(j);
        QVERIFY2(contains(msg, "does not fit"), msg.c_str());
        j["can"]["nodes"][0]["id"] = "0x01";
        QVERIFY(validationError(j).empty());
    }

    void everyNumberReplacedByTextIsNamed()
    {
        // Issue 16: a non-number in semi_axes_mm escaped as [json.exception.type_error.302].
        const Json base = shipped();
        std::vector<std::string> paths;
        forEachNumber(base, "", paths);
        QVERIFY(paths.size() > 100);
        for (const std::string& p : paths) {
            Json j = base;
            j[Json::json_pointer(jsonPointerOf(p))] = "abc";
            const std::string msg = validationError(j);
            QVERIFY2(!msg.empty() && !contains(msg, "ESCAPED") && !contains(msg, "json.exception"),
                     (p + " -> " + msg).c_str());
            QVERIFY2(contains(msg, p), (p + " -> " + msg).c_str());
        }
    }

    void directoryAndFifoRefusedByKind()
    {
        const std::string dir = tmp_.path().toStdString();
        std::string msg = problemOf(readConfigText(dir));
        QVERIFY2(contains(msg, "a directory") && contains(msg, dir), msg.c_str());
        const std::string fifo = tmp_.filePath("fifo.json").toStdString();
        QCOMPARE(::mkfifo(fifo.c_str(), 0600), 0);
        QElapsedTimer t;
        t.start();
        msg = problemOf(readConfigText(fifo));
        QVERIFY2(contains(msg, "FIFO"), msg.c_str());
        QVERIFY(t.elapsed() < 2000);
        // The CLI says the same (no hang, no "unexpected end of input").
        const auto r = test::runCli({"check-config", "--config", dir}, {}, 20000);
        QCOMPARE(r.exitCode, 1);
        QVERIFY2(contains(r.err, "a directory") && !contains(r.err, "end of input"), r.err.c_str());
    }

    // The one edge of a configuration file: read, parsed, validated whole; a broken file comes
    // back as an Error with the field and the reason, a missing one with the path.
    void loadRigConfigNamesTheFieldAndTheReason()
    {
        const std::string good = tmp_.filePath("good.json").toStdString();
        const std::string goodText = shipped().dump(2);
        std::ofstream(good) << goodText;
        const Result<rig::RigConfig> loaded = rig::loadRigConfig(good);
        QVERIFY2(loaded.ok(), loaded.ok() ? "" : loaded.error().message().c_str());
        QCOMPARE(loaded->path, good);
        QCOMPARE(loaded->text, goodText);
        QVERIFY(loaded->root == shipped());
        QVERIFY(std::abs(loaded->checked.cycle.slave.tiltLimit - 25.0 * M_PI / 180.0) < 1e-12);
        QVERIFY(loaded->checked.phantom.has_value());

        Json broken = shipped();
        broken["slave"]["tilt_limit_deg"] = -5;
        const std::string bad = tmp_.filePath("negative-tilt.json").toStdString();
        std::ofstream(bad) << broken.dump(2);
        const Result<rig::RigConfig> refused = rig::loadRigConfig(bad);
        QVERIFY(!refused.ok());
        QCOMPARE(refused.error().what, std::string("slave.tilt_limit_deg"));
        QVERIFY2(contains(refused.error().why, "-5") && contains(refused.error().why, "out of range"),
                 refused.error().why.c_str());
        // The same text as check-config prints for that file.
        const auto cli = test::runCli({"check-config", "--config", bad}, {}, 20000);
        QCOMPARE(cli.exitCode, 1);
        QVERIFY2(contains(cli.err, refused.error().message()), cli.err.c_str());

        const std::string missing = tmp_.filePath("no-such-rig.json").toStdString();
        const Result<rig::RigConfig> absent = rig::loadRigConfig(missing);
        QVERIFY(!absent.ok());
        QCOMPARE(absent.error().what, missing);
        QVERIFY2(contains(absent.error().why, "cannot open the configuration file") &&
                     contains(absent.error().why, "No such file"),
                 absent.error().why.c_str());

        std::ofstream(bad) << "{\"schema_version\": 1,";
        const Result<rig::RigConfig> cut = rig::loadRigConfig(bad);
        QVERIFY(!cut.ok());
        QVERIFY2(contains(cut.error().message(), bad) && contains(cut.error().message(), "not valid JSON"),
                 cut.error().message().c_str());
    }
};

QTEST_GUILESS_MAIN(TestConfigHostile)
#include "tst_config_hostile.moc"
