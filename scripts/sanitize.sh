#!/usr/bin/env bash
# The sanitizer suites of CI (issue 14): scripts/sanitize.sh asan|tsan [CTEST_ARGS...]
#   asan  AddressSanitizer + UndefinedBehaviorSanitizer (errors are fatal): the unit and CLI suites
#         (CTest labels unit and cli), the UI not built (the CLI's `report` needs it: its PDF path is
#         exercised by the ui tests of the normal build).
#   tsan  ThreadSanitizer: the threaded suites - the loop and its rings (rt, control_loop), the
#         recorder (session_recording, session_crash, session_hostile, session_replay) and the whole
#         stack on its threads (sim_rig, cli_scenario, cli_rig), and the console's stack without
#         widgets (app_console_stack: app/console's ConsoleStack and ConsoleController polled on
#         the test's thread). The window's runtime (app/window/console_runtime) is not among them:
#         Debian's Qt is not built with TSan, and every cross-thread signal/slot or QThread
#         hand-over is then reported as a race.
# Only the targets the suites need are built (no UI, no benchmarks): the build-time budget of
# .ci/run (45 min from a fresh clone on 2 cores). Prints the time of each step.
set -euo pipefail
cd "$(dirname "$0")/.."
kind="${1:?usage: scripts/sanitize.sh asan|tsan [CTEST_ARGS...]}"
shift
jobs="$(nproc)"
targets=()
case "$kind" in
  asan)
    preset=asan
    select=(-L '^(unit|cli)$') # ASAN_OPTIONS/UBSAN_OPTIONS (fatal errors): the asan test preset
    ;;
  tsan)
    preset=tsan
    suites=(rt control_loop session_recording session_crash session_hostile session_replay sim_rig
            cli_scenario cli_rig app_console_stack)
    select=(-R "^($(IFS='|'; echo "${suites[*]}"))\$")
    # Only what these suites run: their executables and the CLI they start.
    targets=(needlesteer)
    for s in "${suites[@]}"; do targets+=("test_$s"); done
    ;;
  *)
    echo "scripts/sanitize.sh: unknown sanitizer '$kind' (asan or tsan)" >&2
    exit 2
    ;;
esac
bash scripts/install-deps.sh --test
t0=$(date +%s)
cmake --preset "$preset" -DNEEDLESTEER_BUILD_UI=OFF -DNEEDLESTEER_BUILD_BENCH=OFF >/dev/null
cmake --build --preset "$preset" -j"$jobs" ${targets:+--target "${targets[@]}"}
t1=$(date +%s)
echo "sanitize $kind: build ${preset} in $((t1 - t0)) s"
ctest --preset "$preset" -j"$jobs" --timeout 900 --output-on-failure "${select[@]}" "$@"
t2=$(date +%s)
echo "sanitize $kind: tests in $((t2 - t1)) s (total $((t2 - t0)) s)"
