// needlesteer-console: the GUI entry point. The options (app/console/console_options.hpp, where
// each is described) are parsed into one struct; the application object
// (app/window/console_application.hpp) runs it as Live, Replay or Demo.
#include "app/console/console_options.hpp"
#include "app/window/console_application.hpp"
#include "ui/accessible_label.hpp"
#include "ui/surface_format.hpp"

#include <QApplication>
#include <cstdio>

int main(int argc, char** argv)
{
    ns::ui::setDefaultSurfaceFormat();
    // Qt's X11 session management takes "-session ID": ours is read before QApplication sees it.
    std::string sessionFile;
    std::vector<char*> qtArgs = ns::app::takeSessionArgument(argc, argv, sessionFile);
    int qtArgc = static_cast<int>(qtArgs.size()) - 1;
    QApplication app(qtArgc, qtArgs.data());
    ns::ui::installAccessibleLabels(); // labels read by screen readers (name and text)
    QApplication::setApplicationName(QStringLiteral("needlesteer-console"));
    QApplication::setOrganizationName(QStringLiteral("NeedleSteer"));

    ns::app::ConsoleOptionsResult parsed = ns::app::parseConsoleOptions(QApplication::arguments());
    if (!parsed.help.empty()) {
        std::printf("%s", parsed.help.c_str());
        return 0;
    }
    if (!parsed.options) {
        std::fprintf(stderr, "needlesteer-console: %s\n", parsed.error.c_str());
        return parsed.exitCode;
    }
    parsed.options->sessionFile = sessionFile;
    ns::app::ConsoleApplication console(std::move(*parsed.options));
    if (const int rc = console.start()) return rc;
    return console.exec();
}
