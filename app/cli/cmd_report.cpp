// `needlesteer report FILE --pdf OUT.pdf`: the PDF report of a session (needs the UI library).
#include "app/cli/cli_common.hpp"
#include "core/session/session_error.hpp"
#include "core/session/session_reader.hpp"

#include <ostream>

#ifdef NEEDLESTEER_HAS_UI
#include "ui/report_snapshot.hpp"
#include "ui/report_writer.hpp"

#include <QGuiApplication>
#include <QImage>
#include <cstdlib>
#endif

namespace ns::cli {
namespace {

int runReport(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--pdf", "--snapshot", "--title"}, {"--no-snapshot"});
    if (o.positional.size() != 1 || !o.value("--pdf")) throw UsageError("usage: report FILE --pdf OUT.pdf");
#ifdef NEEDLESTEER_HAS_UI
    // A batch tool: no display needed for a PDF.
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
    static int argc = 1;
    static char name[] = "needlesteer";
    static char* argv[] = {name, nullptr};
    QGuiApplication app(argc, argv);
    try {
        SessionReader reader(o.positional[0]);
        ui::ReportOptions ro;
        ro.pdfPath = QString::fromStdString(*o.value("--pdf"));
        if (auto t = o.value("--title")) ro.title = QString::fromStdString(*t);
        Json snapshot;
        if (auto snap = o.value("--snapshot")) {
            ro.snapshot = QImage(QString::fromStdString(*snap));
            if (ro.snapshot.isNull()) throw UsageError("--snapshot: cannot read the image '" + *snap + "'");
            snapshot = {{"source", *snap}};
        } else if (o.has("--no-snapshot")) {
            ro.snapshotUnavailable = QStringLiteral("left out (--no-snapshot)");
            snapshot = {{"source", nullptr}, {"unavailable", ro.snapshotUnavailable.toStdString()}};
        } else {
            // The slave scene at each pass's deepest point, rendered offscreen (needs X with GLX).
            snapshot = Json::array();
            for (const ui::SnapshotResult& shot : ui::renderPassSnapshots(reader)) {
                ro.passSnapshots.push_back({shot.image, shot.caption, shot.unavailable});
                if (shot.image.isNull()) {
                    snapshot.push_back({{"source", nullptr}, {"unavailable", shot.unavailable.toStdString()}});
                } else {
                    snapshot.push_back(
                        {{"source", "rendered"}, {"width", shot.image.width()}, {"height", shot.image.height()}});
                }
            }
        }
        const int pages = ui::writeSessionReport(reader, ro);
        Json j = {{"report", *o.value("--pdf")}, {"session", reader.path()}, {"pages", pages}, {"snapshot", snapshot}};
        ctx.out << j.dump() << "\n";
        return kExitOk;
    } catch (const SessionError& e) {
        ctx.err << "needlesteer report: " << e.what() << "\n";
        return kExitRefused;
    }
#else
    ctx.err << "needlesteer report: this build has no UI library (NEEDLESTEER_BUILD_UI=OFF); "
               "PDF reports are not available\n";
    return kExitRefused;
#endif
}

const CommandRegistration kRegistration(Command{
    "report", "PDF report of a session file",
    "usage: needlesteer report FILE --pdf OUT.pdf [--snapshot IMAGE | --no-snapshot] [--title TEXT]\n\n"
    "Writes an A4 PDF: cover (one verdict per insertion pass with its figures, loop-timing\n"
    "warnings, date, duration, notes, rig, software version), procedure timeline, force against\n"
    "time and depth with punctures, then one section per plan the operator set (the verdict, the\n"
    "tip at the deepest point and closest to the target, the trajectory against that plan's line\n"
    "in two projections, a 3D snapshot at the deepest point: the slave scene rendered offscreen\n"
    "with VTK, which needs an X display with GLX, e.g. xvfb-run; without one the report says why;\n"
    "--snapshot IMAGE puts a given image in the last pass instead), events and faults, loop\n"
    "statistics against their limits and the configuration used. Prints {\"report\", \"session\",\n"
    "\"pages\", \"snapshot\": [{\"source\": \"rendered\", ...} | {\"source\": null, \"unavailable\": why}\n"
    "per pass] or {\"source\": IMAGE | null, ...} with --snapshot / --no-snapshot}.\n"
    "Exit: 0 written, 1 the session was refused, 2 usage.\n",
    runReport});

} // namespace
} // namespace ns::cli
