#include "core/rt/rt_thread_setup.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <time.h>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define NS_SANITIZER_BUILD 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define NS_SANITIZER_BUILD 1
#endif
#endif

namespace ns {
namespace {

timespec toTimespec(std::int64_t ns)
{
    timespec ts{};
    ts.tv_sec = static_cast<time_t>(ns / 1000000000);
    ts.tv_nsec = static_cast<long>(ns % 1000000000);
    return ts;
}

inline void cpuRelax()
{
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#elif defined(__aarch64__)
    asm volatile("yield");
#endif
}

void appendWarning(RtSetupStatus& s, const char* text)
{
    const std::size_t used = std::strlen(s.warning.data());
    const char* sep = used ? "; " : "real-time: ";
    std::snprintf(s.warning.data() + used, s.warning.size() - used, "%s%s", sep, text);
}

} // namespace

bool sanitizerBuild()
{
#ifdef NS_SANITIZER_BUILD
    return true;
#else
    return false;
#endif
}

std::int64_t monotonicNowNs()
{
    timespec ts{};
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

void sleepUntil(std::int64_t deadlineNs, std::int64_t spinMarginNs)
{
    const std::int64_t sleepTarget = spinMarginNs > 0 ? deadlineNs - spinMarginNs : deadlineNs;
    if (monotonicNowNs() < sleepTarget) {
        const timespec ts = toTimespec(sleepTarget);
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
        }
    }
    if (spinMarginNs > 0) {
        while (monotonicNowNs() < deadlineNs)
            cpuRelax();
    }
}

RtSetupStatus applyRealTimeSettings(const RtRequest& request)
{
    RtSetupStatus s;
    char text[160];
    if (request.cpu >= 0) {
        s.cpuRequested = true;
        cpu_set_t set;
        CPU_ZERO(&set);
        CPU_SET(request.cpu, &set);
        const int rc = pthread_setaffinity_np(pthread_self(), sizeof(set), &set);
        s.cpuPinned = rc == 0;
        if (rc != 0) {
            std::snprintf(text, sizeof text, "pinning to CPU %d refused (%s), the thread may migrate", request.cpu,
                          std::strerror(rc));
            appendWarning(s, text);
        }
    }
    if (request.schedFifo) {
        s.schedFifoRequested = true;
        sched_param param{};
        param.sched_priority = request.fifoPriority;
        const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &param);
        s.schedFifoGranted = rc == 0;
        s.fifoPriority = rc == 0 ? request.fifoPriority : 0;
        if (rc != 0) {
            std::snprintf(text, sizeof text,
                          "SCHED_FIFO priority %d refused (%s), running with normal scheduling: expect larger "
                          "period errors",
                          request.fifoPriority, std::strerror(rc));
            appendWarning(s, text);
        }
    }
    if (request.lockMemory) {
        s.lockMemoryRequested = true;
        if (sanitizerBuild()) {
            appendWarning(s, "memory not locked (sanitizer build), page faults possible");
        } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
            s.memoryLocked = true;
        } else {
            std::snprintf(text, sizeof text, "mlockall refused (%s), page faults possible", std::strerror(errno));
            appendWarning(s, text);
        }
    }
    return s;
}

void prefaultStack(std::size_t bytes)
{
    constexpr std::size_t kChunk = 4096;
    volatile unsigned char block[kChunk];
    for (std::size_t i = 0; i < kChunk; i += 64)
        block[i] = 0;
    if (bytes > kChunk) prefaultStack(bytes - kChunk);
    (void)block[0];
}

} // namespace ns
