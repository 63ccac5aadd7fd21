// can-utils' own readers (log2long, log2asc) read every frame of a trace our writer produced,
// so that other people's tools understand our traces. (Own file: QProcess forks, and ThreadSanitizer
// refuses threads started after a fork from a multi-threaded process, as the tracing tests do.)
#include "hardware/can/can_error.hpp"
#include "hardware/can/candump_log.hpp"
#include "support/can_frames.hpp"

#include <QProcess>
#include <QTemporaryDir>
#include <QtTest>
#include <fstream>

using namespace ns::can;
using namespace ns::can::test;

namespace {

struct Run {
    int exitCode = -1;
    QString out;
};

Run runTool(const QString& program, const QStringList& args, const QString& stdinFile = {})
{
    QProcess p;
    if (!stdinFile.isEmpty()) p.setStandardInputFile(stdinFile);
    p.start(program, args);
    Run r;
    if (!p.waitForStarted(10000) || !p.waitForFinished(30000)) return r;
    r.exitCode = p.exitStatus() == QProcess::NormalExit ? p.exitCode() : -1;
    r.out = QString::fromUtf8(p.readAllStandardOutput());
    return r;
}

} // namespace

class TestCanCanutils : public QObject {
    Q_OBJECT
    QTemporaryDir tmp_;
    std::string path(const char* name) const { return tmp_.filePath(name).toStdString(); }

private slots:
    void log2longAndLog2ascReadOurTraces()
    {
        if (!QFile::exists("/usr/bin/log2long") || !QFile::exists("/usr/bin/log2asc")) {
            QFAIL("can-utils is not installed (scripts/install-deps.sh --test installs it)");
        }
        const auto frames = sampleFrames(11, 120);
        const std::string file = writeTrace(path("ours.log"), frames, "can0");

        // log2long: one line per frame, with our identifier and length in the long format.
        const Run l = runTool("/usr/bin/log2long", {}, QString::fromStdString(file));
        QCOMPARE(l.exitCode, 0);
        const QStringList lines = l.out.split('\n', Qt::SkipEmptyParts);
        QCOMPARE(lines.size(), int(frames.size()));
        for (std::size_t i = 0; i < frames.size(); ++i) {
            const CanFrame& f = frames[i];
            char id[16];
            if (f.error)
                std::snprintf(id, sizeof id, "%08X", f.id | err::kErrorFlag);
            else if (f.extended)
                std::snprintf(id, sizeof id, "%08X", f.id);
            else
                std::snprintf(id, sizeof id, "%03X", f.id);
            const QStringList fields = lines[int(i)].split(' ', Qt::SkipEmptyParts);
            QVERIFY2(fields.size() >= 4, qPrintable(lines[int(i)]));
            QCOMPARE(fields[2], QString(id));
            // Length: "[6]" for classic, "[06]" for FD.
            const QString len = fields[3].mid(1, fields[3].size() - 2);
            QCOMPARE(len.toInt(), int(f.len));
            if (f.rtr) QVERIFY(lines[int(i)].contains("remote request"));
            if (f.error) QVERIFY(lines[int(i)].contains("ERRORFRAME"));
        }

        // log2asc: one event line per frame, FD frames as CANFD events, direction kept.
        const std::string asc = path("ours.asc");
        const Run a = runTool("/usr/bin/log2asc",
                              {"-I", QString::fromStdString(file), "-O", QString::fromStdString(asc), "can0"});
        QCOMPARE(a.exitCode, 0);
        std::ifstream in(asc);
        std::string line;
        int events = 0, fdEvents = 0, errorEvents = 0, tx = 0, rx = 0;
        while (std::getline(in, line)) {
            if (line.empty() || line[0] != ' ') continue; // header lines
            ++events;
            if (line.find("CANFD") != std::string::npos) ++fdEvents;
            if (line.find("ErrorFrame") != std::string::npos) ++errorEvents;
            if (line.find(" Tx ") != std::string::npos) ++tx;
            if (line.find(" Rx ") != std::string::npos) ++rx;
        }
        int expectFd = 0, expectError = 0;
        for (const auto& f : frames) {
            expectFd += f.fd;
            expectError += f.error;
        }
        QCOMPARE(events, int(frames.size()));
        QCOMPARE(fdEvents, expectFd);
        QCOMPARE(errorEvents, expectError);
        QCOMPARE(tx + rx + errorEvents, int(frames.size()));
        QVERIFY(tx > 0 && rx > 0);
    }
};

QTEST_GUILESS_MAIN(TestCanCanutils)
#include "tst_can_canutils.moc"
