#pragma once
// `needlesteer rig-sim` as a child process on loopback buses in busDir, until the object dies
// (the tests that boot it from another process: rig-check, the console's --can loopback).
#include <QProcess>
#include <QString>
#include <QStringList>
#include <string>

namespace ns::test {

class RigSimProcess {
public:
    RigSimProcess(const QString& busDir, const QStringList& extra = {})
    {
        QStringList args{"rig-sim", "--duration", "30", "--bus-dir", busDir};
        args << extra;
        p_.start(NEEDLESTEER_CLI, args);
        p_.waitForStarted(5000);
    }
    ~RigSimProcess()
    {
        if (p_.state() != QProcess::NotRunning) {
            p_.terminate();
            if (!p_.waitForFinished(5000)) {
                p_.kill();
                p_.waitForFinished(5000);
            }
        }
    }
    RigSimProcess(const RigSimProcess&) = delete;
    RigSimProcess& operator=(const RigSimProcess&) = delete;

    /// Waits for the {"event":"ready"} line.
    bool ready()
    {
        while (p_.state() == QProcess::Running || p_.bytesAvailable()) {
            if (p_.canReadLine()) {
                const QByteArray line = p_.readLine();
                if (line.contains("\"event\":\"ready\"")) return true;
                continue;
            }
            if (!p_.waitForReadyRead(10000)) return false;
        }
        return false;
    }
    /// Stops it (SIGTERM) and returns the rest of its output.
    std::string stop()
    {
        p_.terminate();
        p_.waitForFinished(10000);
        return p_.readAllStandardOutput().toStdString();
    }
    int exitCode() const { return p_.exitCode(); }

private:
    QProcess p_;
};

} // namespace ns::test
