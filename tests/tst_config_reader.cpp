// The JSON reader behind every configuration section: fields named in every error.
#include "core/config/json_reader.hpp"

#include <QtTest>

using namespace ns;

class TestConfigReader : public QObject {
    Q_OBJECT
private:
    static std::string errorOf(const std::function<void()>& f)
    {
        try {
            f();
        } catch (const ConfigError& e) {
            return e.what();
        }
        return {};
    }
private slots:
    void readsAnglesInRadians()
    {
        Json j = Json::parse(R"({"a_deg": 90})");
        JsonReader r(j, "sec");
        QCOMPARE(r.angleDeg("a_deg", -180, 180), 3.14159265358979323846 / 2);
    }
    void missingFieldIsNamed()
    {
        Json j = Json::parse(R"({"b": 1})");
        JsonReader r(j, "sec");
        const auto msg = errorOf([&] { r.number("a_n", 0, 1); });
        QVERIFY2(msg.find("sec.a_n") != std::string::npos, msg.c_str());
        QVERIFY2(msg.find("missing") != std::string::npos, msg.c_str());
    }
    void wrongUnitIsNamed()
    {
        Json j = Json::parse(R"({"alpha_rad": 1.0})");
        JsonReader r(j, "m");
        const auto msg = errorOf([&] { r.angleDeg("alpha_deg", 0, 180); });
        QVERIFY2(msg.find("alpha_rad") != std::string::npos && msg.find("wrong unit") != std::string::npos,
                 msg.c_str());
    }
    void nanAndRangeRefused()
    {
        Json j = Json::parse(R"({"x_mm": "NaN", "y_mm": 500, "z_mm": null})");
        JsonReader r(j, "s");
        QVERIFY(errorOf([&] { r.lengthMm("x_mm", 0, 100); }).find("finite") != std::string::npos);
        const auto range = errorOf([&] { r.lengthMm("y_mm", 0, 100); });
        QVERIFY2(range.find("s.y_mm") != std::string::npos && range.find("out of range [0, 100]") != std::string::npos,
                 range.c_str());
        QVERIFY(errorOf([&] { r.lengthMm("z_mm", 0, 100); }).find("null") != std::string::npos);
    }
    void hexIntegers()
    {
        Json j = Json::parse(R"({"id": "0x15", "bad": "0x1g"})");
        JsonReader r(j, "n");
        QCOMPARE(r.integer("id", 0, 127), 0x15LL);
        QVERIFY(!errorOf([&] { r.integer("bad", 0, 127); }).empty());
    }
    void syntaxErrorNamesSource()
    {
        const Result<Json> bad = parseJsonText("{ \"a\": ", "rig.json");
        QVERIFY(!bad.ok());
        const std::string msg = bad.error().message();
        QVERIFY2(msg.find("rig.json") != std::string::npos, msg.c_str());
    }
};

QTEST_GUILESS_MAIN(TestConfigReader)
#include "tst_config_reader.moc"
