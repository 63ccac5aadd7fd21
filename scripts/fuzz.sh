#!/usr/bin/env bash
# Builds the libFuzzer targets (the `fuzz` preset: clang-14, ASan + UBSan) and runs each one from
# its seed corpus in tests/fuzz/corpus/<target>/ for a time budget. A crash, a leak, undefined
# behaviour or a failed check stops with the reproducer kept in build/fuzz/findings/<target>/.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET (default 25)] [TARGET...]
#   NS_FUZZ_RUNS=N instead runs each target for exactly N executions (for the 10^6 figures).
#   scripts/fuzz.sh ci   CI's run (.ci/run): every seed input first (the regressions), then a
#                        fixed number of new inputs per target from a fixed seed (-seed=1), so a
#                        run is repeatable: what passes here passes in CI. 60 s cap per target.
set -euo pipefail
cd "$(dirname "$0")/.."
budget="${1:-25}"
shift || true
ci_mode=0
if [[ "$budget" == "ci" ]]; then ci_mode=1; budget=60; fi
# CI's executions per target: about 10-20 s each on 2 cores (the configuration and session-file
# targets validate a whole rig configuration or open an SQLite file per input: slow ones).
declare -A ci_runs=([fuzz_candump]=3000 [fuzz_canopen]=100000 [fuzz_config]=300 [fuzz_sample_codec]=10000
  [fuzz_session_file]=300 [fuzz_trace_session]=1500 [fuzz_image_header]=20000
  [fuzz_igtl]=100000 [fuzz_batch_lines]=20000)
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=(fuzz_candump fuzz_canopen fuzz_config fuzz_sample_codec fuzz_session_file fuzz_trace_session
    fuzz_image_header fuzz_igtl fuzz_batch_lines)
fi
bash scripts/install-deps.sh --fuzz
start=$(date +%s)
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz -j"$(nproc)"
echo "fuzz: built in $(( $(date +%s) - start )) s"
# One target per core at a time (each libFuzzer run is single-threaded); the result lines are
# printed in the targets' order once all have run.
runOne() {
  local t="$1"
  local corpus="tests/fuzz/corpus/$t"
  local work="build/fuzz/corpus/$t" # new inputs found in CI stay out of the source tree
  local findings="build/fuzz/findings/$t"
  mkdir -p "$work" "$findings"
  local limit=(-max_total_time="$budget")
  if [[ -n "${NS_FUZZ_RUNS:-}" ]]; then limit=(-runs="$NS_FUZZ_RUNS"); fi
  if [[ $ci_mode == 1 ]]; then limit=(-runs="${ci_runs[$t]:-1000}" -seed=1 -max_total_time="$budget"); fi
  local log="build/fuzz/$t.log"
  if ! "build/fuzz/tests/fuzz/$t" "${limit[@]}" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
      -artifact_prefix="$findings/" -print_final_stats=1 "$work" "$corpus" >"$log" 2>&1; then
    {
      echo "fuzz: $t FAILED (reproducer in $findings/):"
      grep -E "ERROR|SUMMARY|fuzz check failed|runtime error|Test unit written" "$log" | head -20 || true
    } >"build/fuzz/$t.result"
    return 1
  fi
  local runs speed
  runs=$(grep -Eo "stat::number_of_executed_units: *[0-9]+" "$log" | grep -Eo "[0-9]+$" || echo "?")
  speed=$(grep -Eo "stat::average_exec_per_sec: *[0-9]+" "$log" | grep -Eo "[0-9]+$" || echo "?")
  echo "fuzz: $t clean: $runs executions, $speed exec/s" >"build/fuzz/$t.result"
}
status=0
for t in "${targets[@]}"; do
  rm -f "build/fuzz/$t.result"
  while (( $(jobs -rp | wc -l) >= $(nproc) )); do wait -n || true; done
  runOne "$t" &
done
wait
for t in "${targets[@]}"; do # the status from each result file (a run that left none failed)
  if [[ -f "build/fuzz/$t.result" ]] && grep -q ' clean: ' "build/fuzz/$t.result"; then
    cat "build/fuzz/$t.result"
  else
    cat "build/fuzz/$t.result" >&2 2>/dev/null || echo "fuzz: $t FAILED (no result; see build/fuzz/$t.log)" >&2
    status=1
  fi
done
echo "fuzz: done in $(( $(date +%s) - start )) s"
exit $status
