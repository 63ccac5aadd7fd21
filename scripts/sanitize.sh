#!/usr/bin/env bash
# The sanitizer suites of CI (issues 14, 16): scripts/sanitize.sh asan|asan-all|asan-gcc|tsan [CTEST_ARGS...]
#   asan      AddressSanitizer + UndefinedBehaviorSanitizer (errors are fatal) on the unit and CLI
#             suites (CTest labels unit and cli), in the fuzz build (build/fuzz: clang-14, -O1,
#             ASan+UBSan, the libraries scripts/fuzz.sh has built already): only the test
#             executables and the CLI are compiled on top. The UI is not built (the CLI's `report`
#             links ui/report, Qt Gui only, and runs here; the widgets are exercised by the ui tests
#             of the normal build).
#   asan-gcc  the same suites with GCC (the asan preset: Debug, build/asan), for a second compiler's
#             checks; not in CI (its own build of every library: ~15 min more on 2 cores).
#   tsan      ThreadSanitizer: the threaded suites - the loop and its rings (rt, control_loop), the
#             recorder (session_recording, session_crash, session_hostile, session_replay), the
#             simulated rig on its threads (sim_rig) and the console's stack without widgets
#             (app_console_stack: app/console's ConsoleStack and ConsoleController polled on the
#             test's thread). The CLI suites (cli_scenario, cli_rig) run the same stack in a child
#             process; they are left out to keep the CLI's own TSan build out of CI's 45 minutes
#             (scripts/sanitize.sh tsan-cli runs them; their real-time-paced cases skip under TSan).
#             The window's runtime (app/window/console_runtime) is not among them: Debian's Qt is
#             not built with TSan, and every cross-thread signal/slot or QThread hand-over is then
#             reported as a race.
# Only the targets the suites need are built (no UI, no benchmarks): the build-time budget of
# .ci/run (45 min from a fresh clone on 2 cores). Prints the time of each step.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:?usage: scripts/sanitize.sh asan|asan-all|asan-gcc|tsan|tsan-cli [CTEST_ARGS...]}"
shift
jobs="$(nproc)"
targets=()
tsan_suites=(rt control_loop session_recording session_crash session_hostile session_replay sim_rig
  app_console_stack)
case "$kind" in
  asan)
    preset=fuzz # the test preset of the same name sets ASAN_OPTIONS/UBSAN_OPTIONS (fatal errors)
    # Left out of CI's asan step: cli_scenario (each case runs whole scenarios in a child process:
    # past its 300 s limit under ASan at load 4), cli_igtl's real-time server runs and cli_rig's two
    # real-time processes (under ASan at load 8 rig-check's SDOs went unanswered within 50 ms, and
    # with 400 ms the drives were not all enabled in time). UBSan's checks keep clang from inlining
    # Eigen's small functions, so code that runs them ~10^7 times is ~50x slower than the gcc build:
    # the phantom CT's voxel loop is written in scalars for that (test_phantom_image 230 -> 45 s,
    # test_planning 127 -> 28 s of CPU), and tst_guidance takes a quarter of its random targets under
    # a sanitizer. The three left out run in the gcc suite, the scenario library under ASan in
    # test_scenario, and every decoder of outside data they use has its fuzz target (igtl,
    # candump, canopen) run under ASan+UBSan by scripts/fuzz.sh. `scripts/sanitize.sh asan-all`
    # runs them too.
    # Their cases that are neither slow nor paced by the clock run all the same, as
    # <suite>_sanitized (tests/CMakeLists.txt, NEEDLESTEER_SANITIZED_CASES_<suite>).
    left_out='cli_scenario|cli_igtl|cli_rig'
    select=(-L '^(unit|cli)$' -E "^(${left_out})\$")
    ;;
  asan-all)
    preset=fuzz
    select=(-L '^(unit|cli)$' -E '_sanitized$') # the whole suites, not their sanitized cases again
    ;;
  asan-gcc)
    preset=asan
    select=(-L '^(unit|cli)$' -E '_sanitized$')
    ;;
  tsan|tsan-cli)
    preset=tsan
    suites=("${tsan_suites[@]}")
    [[ "$kind" == tsan-cli ]] && suites=(cli_scenario cli_rig)
    select=(-R "^($(IFS='|'; echo "${suites[*]}"))\$")
    targets=()
    [[ "$kind" == tsan-cli ]] && targets=(needlesteer) # what the CLI suites start
    for s in "${suites[@]}"; do targets+=("test_$s"); done
    ;;
  *)
    echo "scripts/sanitize.sh: unknown sanitizer '$kind' (asan, asan-all, asan-gcc, tsan or tsan-cli)" >&2
    exit 2
    ;;
esac
bash scripts/install-deps.sh --test # with clang-14 and libFuzzer (the asan suite)
t0=$(date +%s)
cmake --preset "$preset" -DNEEDLESTEER_BUILD_UI=OFF -DNEEDLESTEER_BUILD_BENCH=OFF >/dev/null
if [[ "$kind" == asan || "$kind" == asan-all ]]; then
  # Every test executable (the UI's are not configured here) and the CLI the cli suites start.
  # (The left-out suites' executables too: their _sanitized cases.)
  mapfile -t targets < <(ninja -C build/fuzz -t targets all | grep -Eo '^test_[a-z0-9_]+:' | tr -d ':' | sort -u)
  targets+=(needlesteer)
fi
cmake --build --preset "$preset" -j"$jobs" ${targets:+--target "${targets[@]}"}
t1=$(date +%s)
echo "sanitize $kind: build ${preset} in $((t1 - t0)) s"
ctest --preset "$preset" -j"$jobs" --timeout 900 --output-on-failure "${select[@]}" "$@"
t2=$(date +%s)
echo "sanitize $kind: tests in $((t2 - t1)) s (total $((t2 - t0)) s)"
