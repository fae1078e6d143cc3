#!/usr/bin/env bash
# The scene renders from a fresh Debian 12 machine: install, build, then run `loupe session` on the
# default scene (the paper-002 bench) into out/. Extra arguments go to `loupe session`.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/bootstrap.sh
./scripts/build.sh
./build/src/app/loupe session --out out "$@"
