#!/usr/bin/env bash
# The test suite from a fresh Debian 12 machine: install, build, then every test through ctest,
# under a virtual X display so the window tests run too. Extra arguments go to ctest
# (e.g. -L gl, -LE gl, -R Renderer).
#   ./scripts/test.sh --sanitize [CTEST ARGS]
# builds into build-sanitize/ with AddressSanitizer and UndefinedBehaviorSanitizer and runs the
# tests that need no OpenGL context there (a leak, a bad access or undefined behaviour fails the
# test that met it). Mesa's llvmpipe is left out: it is not ours and not built for ASan.
#   ./scripts/test.sh --tsan [CTEST ARGS]
# builds into build-tsan/ with ThreadSanitizer and runs the tests of the threaded parts: the SHOT
# simulator's server threads and the serial stages, the device watchdog, the Aravis stream, the
# workstation's worker (the window's procedures and wizards, headless) and the trials' jobs. A
# data race fails the test that met it; races inside Debian's libraries are suppressed and listed.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=$(nproc)
if [[ ${1:-} == --sanitize ]]; then
  shift
  ./scripts/bootstrap.sh
  build=build-sanitize
  if [[ ! -f $build/build.ninja ]]; then
    cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DLOUPE_SANITIZE=ON -DLOUPE_BUILD_BENCH=OFF
  fi
  labels=(core render hw calib tracking assembly tools fuzz)
  cmake --build $build --parallel "$jobs" --target loupe_core_tests loupe_render_tests loupe_hw_tests \
    loupe_calib_tests loupe_tracking_tests loupe_assembly_tests loupe_tools_tests loupe_fuzz_replay
  label_regex="^($(IFS='|'; echo "${labels[*]}"))\$"
  # Leaks inside Debian's libraries, which loupe cannot fix, are listed in the suppressions.
  # Full stacks for every allocation, so that a leak inside a library is seen as that library's.
  ASAN_OPTIONS=detect_leaks=1:strict_string_checks=1:fast_unwind_on_malloc=0 \
  LSAN_OPTIONS=suppressions=$PWD/tests/lsan_suppressions.txt:print_suppressions=0 \
  UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir $build --output-on-failure --parallel "$jobs" --timeout 1800 -L "$label_regex" "$@"
  exit
fi
if [[ ${1:-} == --tsan ]]; then
  shift
  ./scripts/bootstrap.sh
  build=build-tsan
  if [[ ! -f $build/build.ninja ]]; then
    cmake -S . -B $build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
      -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DLOUPE_TSAN=ON -DLOUPE_BUILD_BENCH=OFF
  fi
  cmake --build $build --parallel "$jobs" --target loupe_hw_tests loupe_assembly_tests loupe_assembly_gl_tests
  threaded='^(Shot|SerialStages|HardwareBench|DeviceWatchdog|HungCall|Motion|Aravis|MonteCarlo|Workstation|EveryFault/Peg002SerialFault)'
  # Left out: tests that bound wall-clock time (an error within a timeout, a rendered view within
  # a minute), which TSan's 5-15x slowdown breaks (they run in the normal suite).
  timed='(AravisGigEFakeCamera|NoFrameWithinTheTimeout|EveryFaultOnEveryKindOfReply|ACameraVanishingMidStream|WorkstationOnPeg002Bench|WorkstationWizard)'
  # llvmpipe on one thread (Mesa's threads are not built for TSan); OpenCV's loops are serial in
  # these test programs (tests/tsan_serial_opencv.cc).
  LP_NUM_THREADS=0 TSAN_OPTIONS=suppressions=$PWD/tests/tsan_suppressions.txt:second_deadlock_stack=1 \
    ctest --test-dir $build --output-on-failure --parallel "$jobs" --timeout 1800 -R "$threaded" -E "$timed" "$@"
  exit
fi
./scripts/bootstrap.sh
./scripts/build.sh
xvfb-run -a -s "-screen 0 1920x1080x24" \
  ctest --test-dir build --output-on-failure --parallel "$jobs" --timeout 600 "$@"
