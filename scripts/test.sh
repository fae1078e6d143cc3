#!/usr/bin/env bash
# The test suite from a fresh Debian 12 machine: install, build, then every test through ctest,
# under a virtual X display so the window tests run too. Extra arguments go to ctest
# (e.g. -L gl, -LE gl, -R Renderer).
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/bootstrap.sh
./scripts/build.sh
jobs=$(nproc)
xvfb-run -a -s "-screen 0 1920x1080x24" \
  ctest --test-dir build --output-on-failure --parallel "$jobs" --timeout 600 "$@"
