#pragma once
// Whether this test executable is built with a sanitizer (scripts/sanitize.sh, the fuzz build),
// and how much slower it then runs. Used to scale the time limits of child processes and to skip
// the few cases that assert wall-clock pacing, which the sanitizers' slowdown makes meaningless;
// the normal build runs every case.

namespace ns::test {

#if defined(__SANITIZE_THREAD__)
inline constexpr bool kThreadSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
inline constexpr bool kThreadSanitizer = true;
#else
inline constexpr bool kThreadSanitizer = false;
#endif
#else
inline constexpr bool kThreadSanitizer = false;
#endif

#if defined(__SANITIZE_ADDRESS__)
inline constexpr bool kAddressSanitizer = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
inline constexpr bool kAddressSanitizer = true;
#else
inline constexpr bool kAddressSanitizer = false;
#endif
#else
inline constexpr bool kAddressSanitizer = false;
#endif

inline constexpr bool kSanitized = kThreadSanitizer || kAddressSanitizer;
/// Factor for time limits: ThreadSanitizer runs 5-15x slower, ASan+UBSan (-O1, with libFuzzer's
/// coverage in the fuzz build) 3-5x.
inline constexpr int kSlowdown = kThreadSanitizer ? 10 : kAddressSanitizer ? 5 : 1;

} // namespace ns::test
