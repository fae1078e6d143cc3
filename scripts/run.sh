#!/usr/bin/env bash
# The main job from a fresh Debian 12 machine: install, build, then `loupe run` on the simulated
# benches: both procedures (paper 000's alignment, paper 002's peg-in-hole), the report in out/
# (report.html, summary.json, the sessions) and a printed summary; non-zero when a procedure fails.
# Extra arguments go to `loupe run` (e.g. --seed 7, --procedure align000).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/bootstrap.sh
./scripts/build.sh
./build/src/app/loupe run --out out "$@"
