// The CLI's shared I/O layer (app/cli/cli_common, cli_numbers, master_fk_line), called directly:
// numeric lines parsed with from_chars and their errors, numbers written as nlohmann's dump()
// writes them, and master-fk's per-line function writing what the Json object it replaced wrote
// (the same doubles; a number's text is shorter where nlohmann's Grisu2 is not the shortest).
#include "app/cli/cli_common.hpp"
#include "app/cli/cli_numbers.hpp"
#include "app/cli/master_fk_line.hpp"
#include "core/text/number_text.hpp"

#include <QtTest>
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

using namespace ns;
using namespace ns::cli;

namespace {

const std::vector<std::string> kNames{"a", "b", "c", "d"};

std::string usageError(const std::string& line)
{
    try {
        parseNumberLine(line, kNames);
    } catch (const UsageError& e) {
        return e.what();
    }
    return "(accepted)";
}

/// What `master-fk` wrote per line before MasterFkLines: a Json object and its dump().
std::string jsonAnswer(const MasterForwardResult& r)
{
    Json out;
    Json mu = Json::array();
    for (int i = 0; i < 3; ++i)
        mu.push_back(tidy(rad2deg(r.mu[i])));
    out["mu_deg"] = mu;
    out["residual"] = tidy(r.residual);
    out["iterations"] = r.iterations;
    out["status"] = toString(r.status);
    out["tilt_deg"] = tidy(rad2deg(tiltOf(r.mu)));
    out["condition"] = std::isfinite(r.conditionNumber) ? Json(tidy(r.conditionNumber)) : Json(nullptr);
    out["encoder_inconsistent"] = r.encoderInconsistent;
    return out.dump() + "\n";
}

} // namespace

class TestCliIo : public QObject {
    Q_OBJECT
private slots:
    void parsesNumberLines()
    {
        const auto v = parseNumberLine("1 2.5,\t-3e2 , +4", kNames);
        QVERIFY(v);
        QCOMPARE(*v, (std::vector<double>{1, 2.5, -300, 4}));
        QVERIFY(!parseNumberLine("", kNames));
        QVERIFY(!parseNumberLine("  \t", kNames));
        QVERIFY(!parseNumberLine("# 1 2 3", kNames));
        // More numbers than fields: all kept by parseNumberLine, counted by scanNumberLine.
        QCOMPARE(parseNumberLine("1 2 3 4 5 6", kNames)->size(), std::size_t(6));
        std::array<double, 2> two{};
        QCOMPARE(scanNumberLine("7 8 9", kNames, two), std::size_t(3));
        QCOMPARE(two[1], 8.0);
        QCOMPARE(scanNumberLine("#x", kNames, two), kNoNumbers);
    }

    void refusesBadNumbersNamingTheField()
    {
        QCOMPARE(QString::fromStdString(usageError("1 10,5 3")),
                 QString::fromStdString("field 2: '10,5' has a comma between digits: a decimal point is "
                                        "written '.', and numbers are separated by blanks or by a comma "
                                        "followed by a blank"));
        QCOMPARE(usageError("0x10"), std::string("field 1 (a): '0x10' is hexadecimal; numbers are decimal (e.g. 16 or "
                                                 "1.5e3)"));
        QCOMPARE(usageError("1 2 1e400"),
                 std::string("field 3 (c): '1e400' is too large for a double (beyond 1.8e308)"));
        QCOMPARE(usageError("1 4e-320"),
                 std::string("field 2 (b): '4e-320' is too small for a double (below 2.2e-308); write 0"));
        QCOMPARE(usageError("1 2 3 4 abc"), std::string("field 5 (extra): 'abc' is not a number"));
        QCOMPARE(usageError("nan"), std::string("field 1 (a): 'nan' is not finite"));
        QCOMPARE(usageError(std::string("1\0", 2)), std::string("field 1 (a): '1\\x00' contains a NUL byte"));
        try {
            checkFieldCount(2, 3, kNames);
            QFAIL("2 of 3..4 accepted");
        } catch (const UsageError& e) {
            QCOMPARE(std::string(e.what()), std::string("expected 3 or 4 numbers (a b c d), found 2"));
        }
    }

    void writesNumbersAsTheJsonDump()
    {
        std::vector<double> values{
            0.0,      -0.0,     1.0,     -1.0,   0.1,  0.0001, 1e-5,    123.456,
            1e15,     1e16,     1.5e300, 5e-324, 1e21, 0.3,    -2.5e-7, std::numeric_limits<double>::quiet_NaN(),
            HUGE_VAL, -HUGE_VAL};
        std::mt19937_64 rng(7);
        std::uniform_real_distribution<double> mantissa(-10, 10);
        std::uniform_int_distribution<int> exponent(-30, 30);
        for (int i = 0; i < 200000; ++i) {
            const double v = mantissa(rng) * std::pow(10.0, exponent(rng));
            values.push_back(v);
            values.push_back(tidy(v));
        }
        for (double v : values) {
            std::string s;
            appendJsonNumber(s, v);
            QCOMPARE(s, Json(v).dump());
        }
    }

    void tidyIsTheTwelveDigitRoundTrip()
    {
        std::mt19937_64 rng(11);
        std::uniform_real_distribution<double> mantissa(-10, 10);
        std::uniform_int_distribution<int> exponent(-300, 300);
        for (int i = 0; i < 1000000; ++i) {
            const double v = mantissa(rng) * std::pow(10.0, exponent(rng));
            const double old = parseDecimal(formatDecimal(v, 12), -HUGE_VAL, HUGE_VAL).value_or(v);
            QCOMPARE(tidy(v), old);
        }
        // Values whose shortest form has exactly 12, 13 and 14 digits, and round-half cases.
        for (const char* text : {"1.23456789012", "1.234567890125", "1.234567890135", "9.999999999995e10",
                                 "9.9999999999949e-3", "-5.000000000005", "1.0000000000005e300", "0.1", "123.456"}) {
            double v = 0;
            std::from_chars(text, text + std::strlen(text), v);
            const double old = parseDecimal(formatDecimal(v, 12), -HUGE_VAL, HUGE_VAL).value_or(v);
            QCOMPARE(tidy(v), old);
            QCOMPARE(tidy(std::nextafter(v, HUGE_VAL)),
                     parseDecimal(formatDecimal(std::nextafter(v, HUGE_VAL), 12), -HUGE_VAL, HUGE_VAL).value_or(v));
            QCOMPARE(tidy(std::nextafter(v, -HUGE_VAL)),
                     parseDecimal(formatDecimal(std::nextafter(v, -HUGE_VAL), 12), -HUGE_VAL, HUGE_VAL).value_or(v));
        }
        QCOMPARE(tidy(0.0), 0.0);
        QVERIFY(std::isnan(tidy(std::nan(""))));
    }

    void tidyNearTwelveDigitTiesIsTheExactRounding()
    {
        // tidy's fast path scales v to 12 integer digits in double arithmetic and gives up near a
        // tie: doubles a few ulp either side of 12-digit halves (d1..d12 5 x 10^k), over the
        // scaled range's edges too, must round as the exact conversion (to_chars with precision).
        std::mt19937_64 rng(17);
        std::uniform_int_distribution<long long> digits(100000000000LL, 999999999999LL);
        std::uniform_int_distribution<int> exponent(-45, 45);
        const auto exact = [](double v) {
            char buf[48];
            const auto end = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::scientific, 11).ptr;
            double back = 0;
            std::from_chars(buf, end, back);
            return back;
        };
        for (int i = 0; i < 200000; ++i) {
            const std::string text = std::to_string(digits(rng)) + "5e" + std::to_string(exponent(rng));
            double v = 0;
            std::from_chars(text.data(), text.data() + text.size(), v);
            if (i & 1) v = -v;
            for (int step = -3; step <= 3; ++step) {
                double w = v;
                for (int k = 0; k < std::abs(step); ++k)
                    w = std::nextafter(w, step > 0 ? HUGE_VAL : -HUGE_VAL);
                if (tidy(w) != exact(w)) QFAIL(qPrintable(QString::fromStdString(text + " " + formatDecimal(w))));
                char buf[40];
                const std::string s(buf, writeTidyJson(buf, w));
                QCOMPARE(Json::parse(s).get<double>(), exact(w));
            }
        }
        for (double v : {1e-32, 9.99999999999949e-33, 1e33, 9.999999999995e32, 999999999999.5, 99999999999.95})
            QCOMPARE(tidy(v), exact(v));
    }

    void tidyJsonIsTheDumpOfTheTidyValue()
    {
        // writeTidyJson formats tidy's decimal digits itself: it must be what nlohmann's dump()
        // writes for the double tidy returns, over every exponent form and the edges between them.
        std::vector<double> values{0.0,
                                   -0.0,
                                   1.0,
                                   -1.0,
                                   0.1,
                                   0.0001,
                                   0.00012345,
                                   1e-5,
                                   1e15,
                                   9.99e14,
                                   1e16,
                                   1.5e300,
                                   5e-324,
                                   1e21,
                                   0.3,
                                   -2.5e-7,
                                   123.456,
                                   999999999999.5,
                                   9.999999999995e10,
                                   1.234567890125,
                                   99999999999950.0,
                                   std::numeric_limits<double>::quiet_NaN(),
                                   HUGE_VAL,
                                   -HUGE_VAL,
                                   std::numeric_limits<double>::max(),
                                   std::numeric_limits<double>::min()};
        std::mt19937_64 rng(13);
        std::uniform_real_distribution<double> mantissa(-10, 10);
        std::uniform_int_distribution<int> exponent(-310, 310);
        std::uniform_int_distribution<int> near(-8, 18);
        for (int i = 0; i < 500000; ++i) {
            values.push_back(mantissa(rng) * std::pow(10.0, exponent(rng)));
            values.push_back(mantissa(rng) * std::pow(10.0, near(rng)));
            values.push_back(std::round(mantissa(rng) * 1e6) * std::pow(10.0, near(rng) - 6)); // short digits
        }
        // nlohmann's Grisu2 is not always shortest (-8.68990562097e+17 comes out as
        // -8.689905620969999e+17): where the texts differ, writeTidyJson's must be the shorter and
        // read back as exactly the same double; everywhere else they are equal byte for byte.
        std::size_t differ = 0;
        for (double v : values) {
            char buf[40];
            const std::string s(buf, writeTidyJson(buf, v));
            const std::string expected = Json(tidy(v)).dump();
            if (s == expected) continue;
            ++differ;
            const Json back = Json::parse(s);
            const bool same = back.is_number_float() && back.get<double>() == tidy(v) && s.size() < expected.size();
            if (!same) QFAIL(qPrintable(QString::fromStdString(formatDecimal(v) + ": " + s + " vs " + expected)));
        }
        qInfo("%zu of %zu texts shorter than nlohmann's Grisu2 text (same double)", differ, values.size());
        QVERIFY(differ < values.size()); // most are equal: the formats (exponent, ".0") agree
    }

    void masterFkLineWritesWhatTheJsonObjectWrote()
    {
        const MasterGeometry g = MasterGeometry::defaults();
        MasterFkLines lines(g, {});
        MasterFkState reference;
        std::string out;
        int notConverged = 0;
        for (int i = 0; i < 3000; ++i) {
            const double s = i * 1e-3;
            const Vec3 mu(deg2rad(20) * std::sin(2 * kPi * 0.3 * s), deg2rad(15) * std::cos(2 * kPi * 0.2 * s),
                          deg2rad(40) * std::sin(2 * kPi * 0.11 * s));
            Vec4 exact = solveMasterInverse(g, mu).phi;
            if (i % 500 == 250) exact[3] += deg2rad(3); // an inconsistent encoder now and then
            // The reference solves what the line says: degrees in shortest text, read back exactly.
            const auto deg = [](double rad) { return rad2deg(rad); };
            const Vec4 d(deg(exact[0]), deg(exact[1]), deg(exact[2]), deg(exact[3]));
            const Vec4 phi(deg2rad(d[0]), deg2rad(d[1]), deg2rad(d[2]), deg2rad(d[3]));
            std::string line =
                numberText(d[0]) + " " + numberText(d[1]) + ", " + numberText(d[2]) + "\t" + numberText(d[3]);
            MasterForwardResult r;
            if (i % 700 == 350) { // with a guess
                const Vec3 gd(deg(mu[0]), deg(mu[1]), deg(mu[2]));
                line += " " + numberText(gd[0]) + " " + numberText(gd[1]) + " " + numberText(gd[2]);
                r = solveMasterForwardFrom(g, phi, Vec3(deg2rad(gd[0]), deg2rad(gd[1]), deg2rad(gd[2])));
                if (r.status == MasterFkStatus::Converged) {
                    reference.reset();
                    reference.accept(r.mu);
                }
            } else {
                r = solveMasterForward(g, phi, reference);
            }
            notConverged += r.status != MasterFkStatus::Converged;
            out.clear();
            lines.run(line, out);
            // The same object with the same doubles (the text may be shorter than the Json
            // object's: see tidyJsonIsTheDumpOfTheTidyValue).
            QVERIFY2(Json::parse(out) == Json::parse(jsonAnswer(r)), (line + "\n" + out + jsonAnswer(r)).c_str());
        }
        QCOMPARE(lines.allConverged(), notConverged == 0);
        // A far-off cold line (not converging or singular) too.
        MasterFkState cold;
        out.clear();
        MasterFkLines fresh(g, {});
        fresh.run("170 10 170 10", out);
        QCOMPARE(Json::parse(out), Json::parse(jsonAnswer(solveMasterForward(
                                       g, Vec4(deg2rad(170), deg2rad(10), deg2rad(170), deg2rad(10)), cold))));
    }

    void masterFkLineRefusesWithoutWriting()
    {
        MasterFkLines lines(MasterGeometry::defaults(), {});
        std::string out;
        lines.run("# comment", out);
        lines.run("", out);
        QVERIFY(out.empty());
        const auto refused = [&](const std::string& line) -> std::string {
            try {
                lines.run(line, out);
            } catch (const UsageError& e) {
                return e.what();
            }
            return "(accepted)";
        };
        QCOMPARE(refused("1 2 3"), std::string("expected 4 or 7 numbers (phi1_deg phi2_deg phi3_deg phi4_deg mu1_deg "
                                               "mu2_deg mu3_deg), found 3"));
        QCOMPARE(refused("1 2 3 4 5"),
                 std::string("expected 4 numbers (phi1..phi4) or 7 (phi1..phi4 mu1..mu3), found 5"));
        QCOMPARE(refused("10 400 10 170"), std::string("field 2 (phi2_deg): value 400 out of range [-360, 360] deg"));
        QCOMPARE(refused("10 170 10 x"), std::string("field 4 (phi4_deg): 'x' is not a number"));
        QVERIFY(out.empty());
    }
};

QTEST_GUILESS_MAIN(TestCliIo)
#include "tst_cli_io.moc"
