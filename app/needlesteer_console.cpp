// needlesteer-console: the GUI entry point. The options (app/console/console_options.hpp, where
// each is described) are parsed into one struct; the application object
// (app/window/console_application.hpp) runs it as Live, Replay or Demo.
#include "app/console/console_options.hpp"
#include "app/window/console_application.hpp"
#include "ui/accessible_label.hpp"
#include "ui/surface_format.hpp"

#include <QApplication>
#include <cstdio>
#include <malloc.h>
#include <pthread.h>

namespace {

/// The loop locks the process's memory (mlockall, MCL_CURRENT | MCL_FUTURE): every thread's stack
/// is then resident whole, 8 MB each by default (Qt's X and D-Bus threads, its pool, llvmpipe's
/// rasterisers, the loop's, the recorder's, ...). 1 MB is ample for all of them (the loop's thread
/// prefaults 128 kB); the main thread keeps its own.
void smallerThreadStacks()
{
    constexpr std::size_t kThreadStack = 1024 * 1024;
    pthread_attr_t attr;
    if (pthread_attr_init(&attr) != 0) return;
    if (pthread_attr_setstacksize(&attr, kThreadStack) == 0 && pthread_setattr_default_np(&attr) != 0)
        std::fprintf(stderr, "needlesteer-console: the default thread stack size was not changed\n");
    pthread_attr_destroy(&attr);
}

/// With the memory locked (MCL_FUTURE), every page the heap grows by is faulted in at once, and
/// glibc gave the top of the heap back (trim) and big blocks (mmap'd above 128 kB, a threshold it
/// raises as they are freed) after each use. The OpenGL driver allocates and frees its frame's
/// buffers in every render: with everything moving, growing and shrinking the heap (brk, munmap,
/// the faults of the locked pages) took about 7 % of the GUI thread. Freed memory is kept and
/// reused instead (the usual setting of a real-time process): resident memory stays at its peak,
/// which it reached anyway. Allocations of 32 MB and more (image volumes) are still mapped apart
/// and given back.
void keepFreedMemory()
{
    constexpr int kLarge = 32 * 1024 * 1024;
    if (mallopt(M_TRIM_THRESHOLD, kLarge) != 1 || mallopt(M_MMAP_THRESHOLD, kLarge) != 1)
        std::fprintf(stderr, "needlesteer-console: the allocator's trim and mmap thresholds were not changed\n");
}

} // namespace

int main(int argc, char** argv)
{
    smallerThreadStacks(); // before any thread starts
    keepFreedMemory();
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
