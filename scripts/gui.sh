#!/usr/bin/env bash
# The operator's window from a fresh Debian 12 machine: install, build, then `loupe gui` (paper
# 002's simulated bench unless told otherwise; sessions go to out/gui). Needs a display: on a
# machine without one, run it as `xvfb-run -a ./scripts/gui.sh`. Extra arguments go to `loupe gui`
# (e.g. --procedure align000, --bench FILE, --calibration FILE).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/bootstrap.sh
./scripts/build.sh
exec ./build/src/app/loupe gui --out out/gui "$@"
