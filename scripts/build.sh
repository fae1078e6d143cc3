#!/usr/bin/env bash
# Configures and builds loupe into build/ (Ninja, Release with debug info, every core). The debug
# info is line tables only (-g1): enough for perf and backtraces, and the build of a fresh clone
# on 2 cores spends much less time writing and linking full DWARF for Eigen and OpenCV templates.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
if [[ ! -f build/build.ninja ]]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
fi
cmake --build build --parallel "$jobs"
