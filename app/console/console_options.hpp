#pragma once
// needlesteer-console's command line as one struct, parsed by one function (Qt Core only):
// every value checked here, a bad one refused with the option's name, the value and why.
//   --config FILE         rig configuration (default: the shipped default-rig.json)
//   (default)             Live: the real control loop (1 kHz, real time) on the simulated rig, with
//                         a virtual-master dock (sliders, arrow keys, PgUp/PgDn) as the operator's hand
//   --can IFACE[,IFACE2]  Live on the real rig over SocketCAN, one interface per configured bus in
//                         order; --can loopback: loopback buses to a `needlesteer rig-sim` process
//   --bus-dir DIR         where the loopback buses live (default $NEEDLESTEER_BUS_DIR or /tmp)
//   --trace FILE          candump log of every console frame (bus 0: FILE, others FILE.BUS.ext)
//   --script NAME         drive the simulated operator and the buttons by script: align-insert
//   --demo                Demo: animate the views with a synthetic procedure (no rig)
//   --demo-time SECONDS   start the demo at this point of its script
//   --screenshot FILE     save a picture of the whole window (GL views included) ...
//   --quit-after SECONDS  ... and quit after this long
//   --measure-fps SECONDS measure: SECONDS idle in Ready, SECONDS of key presses, SECONDS moving (the
//                         script started then; drawn flat out); print CPU, latency, fps, memory, loop
//   --json                with --measure-fps: the figures also as one JSON line
//   --smooth              antialias the 3D views (FXAA; costly with software OpenGL)
//   --default-layout      ignore the window layout saved by the last session
//   --role ROLE           clinician (default) or engineer (asks the engineer PIN)
//   --pin-file FILE       the engineer PIN from the file's first line instead of the dialog
//   --operator NAME       who is at the console, for the calibration audit log (default $USER)
//   --session FILE        record the run into FILE (taken out before QApplication: takeSessionArgument)
//   --no-record           do not record the run
//   --replay FILE         Replay: a recorded session (no rig): play, pause, seek, speed, events
//   --replay-at SECONDS   start the replay at this time of the session ...
//   --replay-speed X      ... at this speed (0.25 to 8; default 1)
//   --igtl [HOST:]PORT    serve OpenIGTLink (Live only; HOST default 127.0.0.1, another address warned about)
//   --igtl-rate HZ        its send rate (1 to 1000; default 30)
#include <QStringList>
#include <optional>
#include <string>
#include <vector>

namespace ns::app {

/// The three ways the console runs: one application object, one mode.
enum class ConsoleMode { Live, Replay, Demo };

struct ConsoleOptions {
    ConsoleMode mode = ConsoleMode::Live;
    std::string configPath;           ///< "" = the shipped default
    std::string script;               ///< "" or "align-insert" (Live on the simulated rig)
    double demoTime = 0;              ///< s
    std::string screenshot;           ///< "" = none
    std::string images;               ///< --images: a volume file, a DICOM folder or "phantom" ("" = none)
    std::optional<double> quitAfter;  ///< s
    std::optional<double> measureFps; ///< s
    bool measureJson = false;         ///< --json
    bool defaultLayout = false;
    bool smooth = false;
    bool engineer = false;                  ///< --role engineer
    std::optional<std::string> pinFile;     ///< --pin-file
    std::string operatorName;               ///< "" = $USER
    std::vector<std::string> canInterfaces; ///< empty: the simulated rig
    std::string busDirectory;
    std::string tracePath;
    bool record = true;
    std::string sessionFile; ///< --session (see takeSessionArgument)
    std::string replayFile;
    std::optional<double> replayAt; ///< s from the session's start
    double replaySpeed = 1;
    std::string igtl;       ///< "[HOST:]PORT" as checked by igtl::parseHostPort; "" = off
    double igtlRateHz = 30; ///< --igtl-rate
};

struct ConsoleOptionsResult {
    std::optional<ConsoleOptions> options; ///< set when the line was good
    std::string error;                     ///< else why, naming the option ("--quit-after: ...")
    int exitCode = 0;                      ///< 0: ok or help; 1: unknown option; 2: a bad value
    std::string help;                      ///< --help: the text to print (options unset, exitCode 0)
};

/// Parses the arguments (the program name first, as QCoreApplication::arguments()).
ConsoleOptionsResult parseConsoleOptions(const QStringList& arguments);

/// Qt's X11 session management takes "-session ID" (and "--session") from the arguments: ours
/// ("--session FILE", "--session=FILE") is taken out before QApplication sees them. Returns the
/// remaining arguments (argv[0] first, a null pointer last).
std::vector<char*> takeSessionArgument(int argc, char** argv, std::string& sessionFile);

} // namespace ns::app
