#!/usr/bin/env bash
# Installs what is missing, builds the CI preset (warnings are errors) and runs the whole test
# suite with CTest. Usage: scripts/test.sh [PRESET]   (default: ci; also dev, asan, tsan, release)
set -euo pipefail
cd "$(dirname "$0")/.."
preset="${1:-ci}"
bash scripts/install-deps.sh --test
cmake --preset "$preset" >/dev/null
cmake --build --preset "$preset" -j"$(nproc)"
ctest --preset "$preset" -j"$(nproc)" --timeout 600
