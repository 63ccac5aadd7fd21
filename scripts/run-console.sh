#!/usr/bin/env bash
# Installs what is missing, builds, and starts the console on the simulated rig.
# Extra arguments go to needlesteer-console (e.g. --can can0, --role engineer).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake --preset dev >/dev/null
cmake --build --preset dev -j"$(nproc)" --target needlesteer-console needlesteer
if [[ -z "${DISPLAY:-}" && -z "${WAYLAND_DISPLAY:-}" ]]; then
  echo "run-console: no display; starting under Xvfb (xvfb-run)" >&2
  exec xvfb-run -a -s "-screen 0 1280x800x24" build/dev/app/needlesteer-console "$@"
fi
exec build/dev/app/needlesteer-console "$@"
