// The engineer PIN hash (SHA-256, HMAC-SHA256 and PBKDF2-HMAC-SHA256 against published test
// vectors), the "engineer" configuration section, the whole-configuration validation shared by
// check-config and the calibration panel, and the configuration file writer (atomic replace,
// .bak, audit lines).
#include "core/config/config_file.hpp"
#include "core/config/engineer_config.hpp"
#include "hardware/rig/rig_config.hpp"
#include "support/test_support.hpp"
#include "support/verify_ok.hpp"

#include <QTemporaryDir>
#include <QtTest>
#include <cstring>

using namespace ns;

namespace {

Bytes bytesOf(const char* s)
{
    return Bytes(reinterpret_cast<const std::uint8_t*>(s), reinterpret_cast<const std::uint8_t*>(s) + std::strlen(s));
}

std::string hexOf(const Sha256Digest& d)
{
    return toHex(d.data(), d.size());
}

Json defaultConfig()
{
    return parseJsonText(test::readFile(test::resourcePath("config/default-rig.json")), "default-rig.json").value();
}

/// The message of a refused Result or Status ("" when it succeeded).
template <class R> std::string problemOf(const R& r)
{
    return r.ok() ? std::string() : r.error().message();
}

/// validateRigConfig's error message ("field: reason"), or empty when the configuration passes.
std::string validationError(const Json& root)
{
    const auto check = rig::validateRigConfig(root);
    return check.ok() ? std::string() : check.error().message();
}

} // namespace

class TestConfigEngineer : public QObject {
    Q_OBJECT
private slots:
    void sha256Vectors()
    {
        // FIPS 180-4 examples.
        const Bytes abc = bytesOf("abc");
        QCOMPARE(hexOf(sha256(abc.data(), abc.size())),
                 std::string("ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"));
        QCOMPARE(hexOf(sha256(nullptr, 0)),
                 std::string("e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"));
        const Bytes two = bytesOf("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq");
        QCOMPARE(hexOf(sha256(two.data(), two.size())),
                 std::string("248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1"));
        const Bytes million(1'000'000, 'a');
        QCOMPARE(hexOf(sha256(million.data(), million.size())),
                 std::string("cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0"));
    }

    void hmacVectors()
    {
        // RFC 4231 test cases 1 and 2, and 6 (a key longer than the block).
        const Bytes key1(20, 0x0b);
        const Bytes data1 = bytesOf("Hi There");
        QCOMPARE(hexOf(hmacSha256(key1.data(), key1.size(), data1.data(), data1.size())),
                 std::string("b0344c61d8db38535ca8afceaf0bf12b881dc200c9833da726e9376c2e32cff7"));
        const Bytes key2 = bytesOf("Jefe");
        const Bytes data2 = bytesOf("what do ya want for nothing?");
        QCOMPARE(hexOf(hmacSha256(key2.data(), key2.size(), data2.data(), data2.size())),
                 std::string("5bdcc146bf60754e6a042426089575c75a003f089d2739839dec58b964ec3843"));
        const Bytes key6(131, 0xaa);
        const Bytes data6 = bytesOf("Test Using Larger Than Block-Size Key - Hash Key First");
        QCOMPARE(hexOf(hmacSha256(key6.data(), key6.size(), data6.data(), data6.size())),
                 std::string("60e431591ee0b67f0d8a26aacbf5b77f8e0bc6213728c5140546040f0ee37f54"));
    }

    void pbkdf2Vectors()
    {
        // RFC 7914 section 11.
        QCOMPARE(toHex(pbkdf2HmacSha256("passwd", bytesOf("salt"), 1, 64)),
                 std::string("55ac046e56e3089fec1691c22544b605f94185216dde0465e68b9d57c20dacbc"
                             "49ca9cccf179b645991664b39d77ef317c71b845b1e30bd509112041d3a19783"));
        // A PIN with the shipped iteration floor, computed independently (Python's hashlib).
        QCOMPARE(toHex(pbkdf2HmacSha256("1234", *fromHex("0011223344556677"), 1000, 32)),
                 std::string("0fca423ead8b570e6b34dcd222f4b91d7fdd35fa2587ee6a08fd21b6f969ab2a"));
        QCOMPARE(toHex(pbkdf2HmacSha256("1234", *fromHex("0011223344556678"), 1000, 32)),
                 std::string("5b0860eee549e0dbbaf730500dcd4a38d7fe05d37ecf07b0207df616fa587ef0"));
    }

    void hexAndCompare()
    {
        QCOMPARE(toHex(*fromHex("00ff7Fa0")), std::string("00ff7fa0"));
        QVERIFY(!fromHex("abc"));
        QVERIFY(!fromHex("zz"));
        QVERIFY(constantTimeEqual(*fromHex("0102"), *fromHex("0102")));
        QVERIFY(!constantTimeEqual(*fromHex("0102"), *fromHex("0103")));
        QVERIFY(!constantTimeEqual(*fromHex("0102"), *fromHex("010200")));
    }

    void shippedPinVerifies()
    {
        const auto e = EngineerConfig::fromRoot(defaultConfig()).value();
        QVERIFY(e.has_value());
        QVERIFY(e->verifyPin("2468"));
        QVERIFY(!e->verifyPin("2469"));
        QVERIFY(!e->verifyPin(""));
    }

    void saltAndIterationsMatter()
    {
        const EngineerConfig a = EngineerConfig::forPin("8642", *fromHex("0011223344556677"), 1000).value();
        const EngineerConfig b = EngineerConfig::forPin("8642", *fromHex("0011223344556678"), 1000).value();
        QVERIFY(a.pinHash != b.pinHash);
        QVERIFY(a.verifyPin("8642") && b.verifyPin("8642"));
        EngineerConfig c = a;
        c.salt = b.salt; // the hash of a with the salt of b: refused
        QVERIFY(!c.verifyPin("8642"));
        c = a;
        c.iterations = 1001;
        QVERIFY(!c.verifyPin("8642"));
        // Round trip through the configuration's JSON.
        const EngineerConfig back = EngineerConfig::fromJson(JsonReader(a.toJson(), "engineer"));
        QVERIFY(back.pinHash == a.pinHash && back.salt == a.salt && back.iterations == 1000u);
    }

    void pinRules()
    {
        QVERIFY(pinProblem("1234").empty());
        QVERIFY(pinProblem("123456789012").empty());
        QVERIFY(pinProblem("123").find("at least 4") != std::string::npos);
        QVERIFY(pinProblem("12a4").find("digits only") != std::string::npos);
        QVERIFY(pinProblem("1234567890123").find("at most 12") != std::string::npos);
        QVERIFY(problemOf(EngineerConfig::forPin("12", *fromHex("0011223344556677"), 1000)).find("at least 4") !=
                std::string::npos);
        QVERIFY(randomSalt(16) != randomSalt(16));
    }

    void sectionErrorsNameTheField()
    {
        Json root = defaultConfig();
        Json bad = root;
        bad["engineer"]["pin_pbkdf2_sha256"] = "abcd";
        std::string msg = problemOf(EngineerConfig::fromRoot(bad));
        QVERIFY2(msg.find("engineer.pin_pbkdf2_sha256") != std::string::npos &&
                     msg.find("expected 32") != std::string::npos,
                 msg.c_str());
        bad = root;
        bad["engineer"]["salt_hex"] = "xyz1";
        msg = problemOf(EngineerConfig::fromRoot(bad));
        QVERIFY2(msg.find("engineer.salt_hex") != std::string::npos && msg.find("hexadecimal") != std::string::npos,
                 msg.c_str());
        bad = root;
        bad["engineer"]["iterations"] = 10;
        msg = problemOf(EngineerConfig::fromRoot(bad));
        QVERIFY2(msg.find("engineer.iterations") != std::string::npos, msg.c_str());
        bad = root;
        bad["engineer"]["pin"] = "2468";
        msg = problemOf(EngineerConfig::fromRoot(bad));
        QVERIFY2(msg.find("engineer.pin") != std::string::npos && msg.find("unknown key") != std::string::npos,
                 msg.c_str());
        // The whole-configuration validation runs the same section check.
        msg = validationError(bad);
        QVERIFY2(msg.find("engineer.pin") != std::string::npos, msg.c_str());
        // No section: valid, and no engineer entry.
        root.erase("engineer");
        QVERIFY(!EngineerConfig::fromRoot(root).value().has_value());
        const auto noEngineer = rig::validateRigConfig(root);
        NS_VERIFY_OK(noEngineer);
        QVERIFY(!noEngineer->engineer.has_value());
    }

    void wholeConfigValidation()
    {
        // Both shipped configurations pass; a field of every loader is checked by it.
        const auto shipped = rig::validateRigConfig(defaultConfig());
        NS_VERIFY_OK(shipped);
        QVERIFY(shipped->engineer.has_value());
        NS_VERIFY_OK(rig::validateRigConfig(
            parseJsonText(test::readFile(test::resourcePath("config/classic-can-rig.json")), "classic").value()));
        const std::pair<const char*, Json> cases[] = {
            {"/master/chains/1/encoder_direction", 0},
            {"/slave/tilt_limit_deg", 500},
            {"/force/cutoff_hz", 900},
            {"/can/buses/0/nominal_bitrate_bps", -5},
            {"/phantom/layers/0/thickness_mm", -1},
            {"/teleop/orientation_scale", -2},
        };
        for (const auto& [pointer, value] : cases) {
            Json bad = defaultConfig();
            bad[Json::json_pointer(pointer)] = value;
            std::string field = std::string(pointer).substr(1);
            const std::string msg = validationError(bad);
            QVERIFY2(!msg.empty(), pointer);
            // The error names the section of the edited field.
            const std::string section = field.substr(0, field.find('/'));
            QVERIFY2(msg.rfind(section, 0) == 0, (std::string(pointer) + " -> " + msg).c_str());
        }
    }

    void jsonPointers()
    {
        QCOMPARE(jsonPointerOf("master.chains[2].encoder_offset_deg"),
                 std::string("/master/chains/2/encoder_offset_deg"));
        QCOMPARE(jsonPointerOf("engineer"), std::string("/engineer"));
    }

    void atomicWriteKeepsBackupAndOrder()
    {
        QTemporaryDir dir;
        const std::string path = dir.filePath("rig.json").toStdString();
        const std::string original = "{\n  \"zeta\": 1,\n  \"alpha\": {\"b\": [1, 2], \"a\": 2}\n}\n";
        QVERIFY(writeFileAtomically(path, original).ok());
        QVERIFY(!QFile::exists(QString::fromStdString(path + ".bak"))); // nothing to keep the first time
        const std::string updated =
            applyChangesToText(original, {{"alpha.b[1]", 2, 5}, {"alpha.c_mm", Json(), 3}}, path).value();
        QVERIFY(updated.find("\"zeta\"") < updated.find("\"alpha\"")); // key order of the file kept
        const Json back = Json::parse(updated);
        QCOMPARE(back["alpha"]["b"][1].get<int>(), 5);
        QCOMPARE(back["alpha"]["c_mm"].get<int>(), 3);
        QVERIFY(writeFileAtomically(path, updated).ok());
        QCOMPARE(test::readFile(path), updated);
        QCOMPARE(test::readFile(path + ".bak"), original);
        QVERIFY(!QFile::exists(QString::fromStdString(path + ".tmp")));
        // A path that does not exist is refused, naming the field.
        const std::string msg = problemOf(applyChangesToText(original, {{"nope.x", Json(), 1}}, path));
        QVERIFY2(msg.rfind("nope.x", 0) == 0, msg.c_str());
        // An unwritable place: refused with the file named, the old file untouched.
        const std::string bad = dir.filePath("missing-dir/rig.json").toStdString();
        QVERIFY(problemOf(writeFileAtomically(bad, "{}")).rfind(bad, 0) == 0);
    }

    void auditLinesCarryWhoWhenFieldOldNew()
    {
        const auto when = std::chrono::system_clock::time_point(std::chrono::seconds(1797033600)); // 2026-12-12
        QCOMPARE(isoUtc(when), std::string("2026-12-12T00:00:00Z"));
        const auto lines = auditLines("alice", isoUtc(when), "/tmp/rig.json",
                                      {{"force.scale", 1.0, 0.8}, {"can.nodes[0].id", "0x01", "0x21"}});
        QCOMPARE(lines.size(), std::size_t(2));
        const Json a = Json::parse(lines[0]);
        QCOMPARE(a["who"].get<std::string>(), std::string("alice"));
        QCOMPARE(a["when"].get<std::string>(), std::string("2026-12-12T00:00:00Z"));
        QCOMPARE(a["field"].get<std::string>(), std::string("force.scale"));
        QCOMPARE(a["old"].get<double>(), 1.0);
        QCOMPARE(a["new"].get<double>(), 0.8);
        QCOMPARE(Json::parse(lines[1])["new"].get<std::string>(), std::string("0x21"));
        QTemporaryDir dir;
        const std::string log = dir.filePath("rig.json.audit.jsonl").toStdString();
        QVERIFY(appendAuditLines(log, lines).ok());
        QVERIFY(appendAuditLines(log, {lines[0]}).ok());
        QCOMPARE(test::readFile(log), lines[0] + "\n" + lines[1] + "\n" + lines[0] + "\n");
        QCOMPARE(auditLogPathFor("/x/rig.json"), std::string("/x/rig.json.audit.jsonl"));
    }
};

QTEST_GUILESS_MAIN(TestConfigEngineer)
#include "tst_config_engineer.moc"
