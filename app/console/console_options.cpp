#include "app/console/console_options.hpp"

#include "app/console/console_stack.hpp"
#include "core/text/number_text.hpp"
#include "hardware/igtl/igtl_server.hpp"

#include <QCommandLineParser>
#include <QCoreApplication>
#include <stdexcept>

namespace ns::app {

namespace {

/// A bad value: the message names the option (the caller prints "needlesteer-console: " first).
struct BadValue : std::runtime_error {
    using std::runtime_error::runtime_error;
};

QString tr(const char* text)
{
    return QCoreApplication::translate("main", text);
}

void addOptions(QCommandLineParser& p)
{
    const QString seconds = QStringLiteral("SECONDS"), file = QStringLiteral("FILE");
    p.setApplicationDescription(tr("NeedleSteer operator console"));
    p.addHelpOption();
    p.addOptions({
        {QStringLiteral("role"), tr("Console role: clinician or engineer."), QStringLiteral("ROLE"),
         QStringLiteral("clinician")},
        {QStringLiteral("pin-file"), tr("Engineer PIN from this file instead of the dialog (tests, screenshots)."),
         file},
        {QStringLiteral("operator"), tr("Who is at the console (calibration audit log)."), QStringLiteral("NAME")},
        {QStringLiteral("can"),
         tr("Real buses: SocketCAN interfaces, one per configured bus (comma-separated), or 'loopback' for a "
            "needlesteer rig-sim process."),
         QStringLiteral("IFACE[,IFACE2]")},
        {QStringLiteral("bus-dir"), tr("Directory of the loopback buses."), QStringLiteral("DIR")},
        {QStringLiteral("trace"), tr("candump log of every console frame."), file},
        {QStringLiteral("config"), tr("Rig configuration file."), file},
        {QStringLiteral("script"), tr("Scripted operator on the simulated rig: align-insert."), QStringLiteral("NAME")},
        {QStringLiteral("demo"), tr("Animate the views with a synthetic procedure.")},
        {QStringLiteral("demo-time"), tr("Start the demo at this time (s)."), seconds, QStringLiteral("0")},
        {QStringLiteral("screenshot"), tr("Save a picture of the window on quitting."), file},
        {QStringLiteral("images"),
         tr("Show these images at start: a NRRD or MetaImage file, a DICOM series folder, or 'phantom' (the "
            "simulated phantom's CT)."),
         QStringLiteral("PATH")},
        {QStringLiteral("quit-after"), tr("Quit after this many seconds."), seconds},
        {QStringLiteral("measure-fps"),
         tr("Measure idle CPU, key-to-view latency, fps and CPU per frame while moving, memory, loop timing."),
         seconds},
        {QStringLiteral("json"), tr("With --measure-fps: also print the figures as one JSON line.")},
        {QStringLiteral("default-layout"), tr("Ignore the saved window layout.")},
        {QStringLiteral("smooth"), tr("Antialias the 3D views (FXAA).")},
        {QStringLiteral("session"), tr("Record the run into this session file."), file},
        {QStringLiteral("no-record"), tr("Do not record the run.")},
        {QStringLiteral("replay"), tr("Replay a recorded session (no rig)."), file},
        {QStringLiteral("replay-at"), tr("Start the replay at this session time (s)."), seconds},
        {QStringLiteral("replay-speed"), tr("Replay speed (0.25 to 8)."), QStringLiteral("X"), QStringLiteral("1")},
        {QStringLiteral("igtl"), tr("Serve OpenIGTLink (3D Slicer) on [HOST:]PORT (host default 127.0.0.1)."),
         QStringLiteral("[HOST:]PORT")},
        {QStringLiteral("igtl-rate"), tr("OpenIGTLink send rate (1 to 1000 Hz)."), QStringLiteral("HZ"),
         QStringLiteral("30")},
    });
}

std::string text(const QCommandLineParser& p, const char* name)
{
    return p.value(QString::fromLatin1(name)).toStdString();
}

/// The option's value in [lo, hi], or BadValue "--NAME needs WHAT: 'VALUE' REASON".
double number(const QCommandLineParser& p, const char* name, double lo, double hi, const char* what)
{
    const std::string value = text(p, name);
    std::string reason;
    if (const auto v = parseDecimal(value, lo, hi, &reason)) return *v;
    throw BadValue(std::string("--") + name + " needs " + what + ": " + quoteToken(value) + " " + reason);
}

std::optional<double> seconds(const QCommandLineParser& p, const char* name)
{
    if (!p.isSet(QString::fromLatin1(name))) return std::nullopt;
    return number(p, name, 0, 1e9, "a non-negative number of seconds");
}

void readModes(const QCommandLineParser& p, ConsoleOptions& o)
{
    const auto set = [&p](const char* name) { return p.isSet(QString::fromLatin1(name)); };
    o.script = text(p, "script");
    if (!o.script.empty() && o.script != "align-insert")
        throw BadValue("unknown --script '" + o.script + "' (align-insert)");
    if (set("can")) {
        o.canInterfaces = splitInterfaces(text(p, "can"));
        if (o.canInterfaces.empty()) throw BadValue("--can needs an interface name (e.g. can0,can1 or loopback)");
        if (!o.script.empty() || set("demo"))
            throw BadValue("--script and --demo run on the simulated rig, not with --can");
    }
    if (set("demo")) o.mode = ConsoleMode::Demo;
    if (set("replay")) {
        if (set("measure-fps") || set("demo") || set("script") || set("can"))
            throw BadValue("--replay does not go with --demo, --script, --measure-fps or --can");
        o.mode = ConsoleMode::Replay;
        o.replayFile = text(p, "replay");
        o.replaySpeed = number(p, "replay-speed", 1e-9, 1e9, "a positive number");
        o.replayAt = seconds(p, "replay-at");
    }
}

void readIgtl(const QCommandLineParser& p, ConsoleOptions& o)
{
    o.igtlRateHz = number(p, "igtl-rate", 1, 1000, "a send rate in Hz");
    if (!p.isSet(QStringLiteral("igtl"))) return;
    if (o.mode != ConsoleMode::Live) throw BadValue("--igtl serves the live rig: not with --demo or --replay");
    o.igtl = text(p, "igtl");
    igtl::ServerConfig checked;
    if (const Status s = igtl::parseHostPort(o.igtl, checked); !s.ok()) throw BadValue(s.error().message());
}

ConsoleOptions read(const QCommandLineParser& p)
{
    ConsoleOptions o;
    const std::string role = text(p, "role");
    if (role != "clinician" && role != "engineer")
        throw BadValue("unknown --role '" + role + "' (clinician, engineer)");
    o.engineer = role == "engineer";
    if (p.isSet(QStringLiteral("pin-file"))) o.pinFile = text(p, "pin-file");
    o.operatorName = text(p, "operator");
    o.configPath = text(p, "config");
    readModes(p, o);
    o.busDirectory = text(p, "bus-dir");
    o.tracePath = text(p, "trace");
    o.demoTime = seconds(p, "demo-time").value_or(0);
    o.screenshot = text(p, "screenshot");
    o.images = text(p, "images");
    o.quitAfter = seconds(p, "quit-after");
    o.measureFps = seconds(p, "measure-fps");
    o.measureJson = p.isSet(QStringLiteral("json"));
    o.defaultLayout = p.isSet(QStringLiteral("default-layout"));
    o.smooth = p.isSet(QStringLiteral("smooth"));
    o.record = !p.isSet(QStringLiteral("no-record"));
    o.sessionFile = text(p, "session");
    readIgtl(p, o);
    return o;
}

} // namespace

ConsoleOptionsResult parseConsoleOptions(const QStringList& arguments)
{
    QCommandLineParser parser;
    addOptions(parser);
    ConsoleOptionsResult r;
    if (!parser.parse(arguments)) {
        r.error = parser.errorText().toStdString();
        r.exitCode = 1;
        return r;
    }
    if (parser.isSet(QStringLiteral("help"))) {
        r.help = parser.helpText().toStdString();
        return r;
    }
    try {
        r.options = read(parser);
    } catch (const BadValue& e) { // an option's value refused by read(): the message and exit code 2
        r.error = e.what();
        r.exitCode = 2;
    }
    return r;
}

std::vector<char*> takeSessionArgument(int argc, char** argv, std::string& sessionFile)
{
    std::vector<char*> rest;
    for (int i = 0; i < argc; ++i) {
        const std::string a = argv[i];
        if ((a == "--session" || a == "-session") && i + 1 < argc)
            sessionFile = argv[++i];
        else if (a.rfind("--session=", 0) == 0)
            sessionFile = a.substr(10);
        else
            rest.push_back(argv[i]);
    }
    rest.push_back(nullptr);
    return rest;
}

} // namespace ns::app
