#!/usr/bin/env bash
# Installs every Debian 12 package that loupe's build, tests and tools need. Idempotent: when all
# are present it does nothing; otherwise one `apt-get update`, then one install.
set -euo pipefail

packages=(
  # toolchain
  g++ cmake ninja-build pkg-config git
  # libraries
  libeigen3-dev libopencv-dev nlohmann-json3-dev libcli11-dev
  libtinygltf-dev libstb-dev libassimp-dev
  # the operator window: Dear ImGui 1.86 (its GLFW and OpenGL 3 backends are in libimgui.a)
  libimgui-dev
  # ray casting (Embree 3)
  libembree-dev
  # GenICam cameras (Aravis; its pkg-config file needs libusb's) and its tools (the fake GigE camera)
  libaravis-dev libusb-1.0-0-dev aravis-tools
  # OpenGL: headers, glvnd, Mesa's EGL/GLX and llvmpipe for machines without a GPU, GLFW
  libegl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libglx-mesa0 libglfw3-dev
  # tests and benchmarks; a virtual display for the window tests
  libgtest-dev libgmock-dev libbenchmark-dev xvfb xauth
  # the Debian package (scripts/package.sh: CPack's dpkg-shlibdeps and its file type check); its test
  # hides the source tree with a private mount (unshare, mount) and reads its JSON with python3
  dpkg-dev file util-linux mount python3
  # OpenCV's sample images (the intrinsics calibration is checked against them)
  opencv-doc
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
if ((${#missing[@]} == 0)); then
  echo "bootstrap: all ${#packages[@]} packages present"
  exit 0
fi

sudo=()
if [[ $(id -u) -ne 0 ]]; then sudo=(sudo); fi
echo "bootstrap: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update
"${sudo[@]}" apt-get install -y --no-install-recommends "${missing[@]}"
