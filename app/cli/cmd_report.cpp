// `needlesteer report FILE --pdf OUT.pdf`: the PDF report of a session (ui/report, Qt Gui only).
// The command-line tool links no VTK: the 3D view is an image given with --snapshot, or the pass
// says that the command-line tool does not draw it.
#include "app/cli/cli_common.hpp"
#include "core/session/session_reader.hpp"
#include "core/text/output_path.hpp"
#include "ui/report/writer.hpp"

#include <QGuiApplication>
#include <QImage>
#include <ostream>

namespace ns::cli {
namespace {

/// What every pass without a given image says instead of the 3D view.
constexpr const char* kNotDrawn =
    "not drawn by the command-line tool (it links no VTK); give a rendered image with --snapshot";

/// The 3D view options: a given image for the last pass, none, or the "not drawn" note; the
/// JSON that says which.
Json snapshotOptions(const Options& o, ui::ReportOptions& ro)
{
    if (auto snap = o.value("--snapshot")) {
        ro.snapshot = QImage(QString::fromStdString(*snap));
        if (ro.snapshot.isNull()) throw UsageError("--snapshot: cannot read the image '" + *snap + "'");
        ro.snapshotUnavailable = QString::fromUtf8(kNotDrawn);
        return {{"source", *snap}};
    }
    ro.snapshotUnavailable = o.has("--no-snapshot") ? QStringLiteral("left out (--no-snapshot)") : QString(kNotDrawn);
    return {{"source", nullptr}, {"unavailable", ro.snapshotUnavailable.toStdString()}};
}

int runReport(CommandContext& ctx)
{
    const Options o = parseOptions(ctx.args, {"--pdf", "--snapshot", "--title"}, {"--no-snapshot"});
    if (o.positional.size() != 1 || !o.value("--pdf")) throw UsageError("usage: report FILE --pdf OUT.pdf");
    // The PDF never replaces the session or the snapshot it is made of (an existing PDF is replaced).
    const OutputPathRules rules{
        "--pdf",
        {{"the session", o.positional[0]}, {"the snapshot", o.value("--snapshot").value_or("")}},
        false,
        false};
    if (const Status s = checkOutputPath(*o.value("--pdf"), rules); !s.ok()) {
        ctx.err << "needlesteer report: " << s.error().message() << "\n";
        return kExitRefused;
    }
    // A batch tool: no display needed for a PDF.
    if (qEnvironmentVariableIsEmpty("QT_QPA_PLATFORM")) qputenv("QT_QPA_PLATFORM", "offscreen");
    static int argc = 1;
    static char name[] = "needlesteer";
    static char* argv[] = {name, nullptr};
    QGuiApplication app(argc, argv);
    const auto refused = [&](const Error& e) {
        ctx.err << "needlesteer report: " << e.message() << "\n";
        return kExitRefused;
    };
    const Result<SessionReader> reader = SessionReader::open(o.positional[0]);
    if (!reader) return refused(reader.error());
    ui::ReportOptions ro;
    ro.pdfPath = QString::fromStdString(*o.value("--pdf"));
    if (auto t = o.value("--title")) ro.title = QString::fromStdString(*t);
    const Json snapshot = snapshotOptions(o, ro);
    const Result<int> pages = ui::writeSessionReport(*reader, ro);
    if (!pages) return refused(pages.error());
    Json j = {{"report", *o.value("--pdf")}, {"session", reader->path()}, {"pages", *pages}, {"snapshot", snapshot}};
    ctx.out << j.dump() << "\n";
    return kExitOk;
}

const CommandRegistration kRegistration(Command{
    "report", "PDF report of a session file",
    "usage: needlesteer report FILE --pdf OUT.pdf [--snapshot IMAGE | --no-snapshot] [--title TEXT]\n\n"
    "Writes an A4 PDF: cover (one verdict per insertion pass with its figures, loop-timing\n"
    "warnings, date, duration, notes, rig, software version), procedure timeline, force against\n"
    "time and depth with punctures, then one section per plan the operator set (the verdict, the\n"
    "tip at the deepest point and closest to the target, the trajectory against that plan's line\n"
    "in two projections; the 3D view at the deepest point is not drawn by this tool, which links\n"
    "no VTK: the pass says so, --snapshot IMAGE puts a given image in the last pass), events and\n"
    "faults, loop statistics against their limits and the configuration used. Prints {\"report\",\n"
    "\"session\", \"pages\", \"snapshot\": {\"source\": IMAGE | null, \"unavailable\": why}}.\n"
    "Exit: 0 written, 1 the session was refused or the PDF could not be written, 2 usage.\n",
    runReport});

} // namespace
} // namespace ns::cli
