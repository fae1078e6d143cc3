#!/usr/bin/env bash
# loupe's Debian package from a fresh Debian 12 machine: install the build's packages, build, then
# CPack into build/loupe_<version>_amd64.deb (stripped; Depends from the libraries it links).
# Install it with `sudo apt-get install ./build/loupe_<version>_amd64.deb`.
set -euo pipefail
cd "$(dirname "$0")/.."
./scripts/bootstrap.sh
./scripts/build.sh
cpack --config build/CPackConfig.cmake -B build -G DEB
ls -l build/loupe_*_amd64.deb
