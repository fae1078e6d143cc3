#!/usr/bin/env bash
# Fuzzes every input loupe reads (fuzz/targets/), SECONDS each (default 60), with libFuzzer under
# ASan + UBSan: installs clang, builds the fuzz programs into build-fuzz/, then runs them one after
# the other from their seeds (fuzz/seeds.txt) and the inputs kept under tests/fuzz/.
#   ./scripts/fuzz.sh [SECONDS] [TARGET...]
# The corpus each run grows is kept in build-fuzz/corpus/<target>/ for the next run; a crash, a
# hang (> 1 s), a leak or an out-of-memory is written to build-fuzz/findings/<target>/ and makes
# the script fail. To keep one as a regression case, copy it into tests/fuzz/<target>/: ctest's
# FuzzReplay.<target> then replays it in every build. A table of executions per target ends it.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || ((seconds == 0)); then
  echo "usage: scripts/fuzz.sh [SECONDS] [TARGET...]   (SECONDS: a whole number > 0)" >&2
  exit 2
fi

./scripts/bootstrap.sh
# libFuzzer and the sanitizers' runtimes come with clang; llvm-symbolizer names the frames.
if ! command -v clang++-14 >/dev/null || ! command -v llvm-symbolizer-14 >/dev/null; then
  sudo=()
  ((EUID != 0)) && sudo=(sudo)
  "${sudo[@]}" apt-get update
  "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends clang-14 llvm-14
fi

build=build-fuzz
if [[ ! -f $build/build.ninja ]]; then
  cmake -S . -B $build -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1" -DLOUPE_FUZZ=ON -DLOUPE_BUILD_TESTS=OFF -DLOUPE_BUILD_BENCH=OFF
fi
cmake --build $build --target loupe_fuzz_programs --parallel "$(nproc)"

targets=("$@")
if ((${#targets[@]} == 0)); then
  for source in fuzz/targets/*.cc; do targets+=("$(basename "$source" .cc)"); done
fi
export ASAN_SYMBOLIZER_PATH=/usr/bin/llvm-symbolizer-14
export UBSAN_OPTIONS=print_stacktrace=1
# Leaks inside libraries, which loupe cannot fix, are listed there; every other leak is a finding.
export LSAN_OPTIONS=suppressions=$PWD/tests/lsan_suppressions.txt:print_suppressions=0
summary=()
failed=0
for i in "${!targets[@]}"; do
  name=${targets[$i]}
  program=$build/fuzz/loupe_fuzz_$name
  [[ -x $program ]] || { echo "fuzz: no target '$name' (fuzz/targets/$name.cc)" >&2; exit 2; }
  corpus=$build/corpus/$name
  findings=$build/findings/$name
  log=$build/logs/$name.log
  mkdir -p "$corpus" "$findings" "$(dirname "$log")"
  # Seeds and kept cases join the corpus (libFuzzer names inputs by content, so nothing doubles).
  while read -r target path; do
    [[ $target == "$name" ]] || continue
    [[ $path == /* ]] || path=$PWD/$path
    if [[ -d $path ]]; then cp -r "$path"/. "$corpus"/; else cp "$path" "$corpus"/; fi
  done < <(grep -v '^#' fuzz/seeds.txt)
  [[ -d tests/fuzz/$name ]] && cp -r tests/fuzz/"$name"/. "$corpus"/
  before=$(find "$findings" -type f | wc -l)
  echo "fuzz [$((i + 1))/${#targets[@]}] $name: ${seconds} s from $(find "$corpus" -type f | wc -l) inputs (log: $log)"
  status=0
  "$program" -max_total_time="$seconds" -timeout=1 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$findings/" "$corpus" >"$log" 2>&1 || status=$?
  runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  found=$(($(find "$findings" -type f | wc -l) - before))
  if ((status != 0 || found > 0)); then
    failed=1
    echo "fuzz: $name FAILED (exit $status, $found new finding(s) in $findings):"
    grep -m 3 -E 'ERROR: |runtime error|SUMMARY' "$log" | sed 's/^/  /' || true
  fi
  summary+=("$(printf '%-26s %8s runs %7s/s  corpus %5s  findings %s' "$name" "$runs" \
    "$((runs / seconds))" "$(find "$corpus" -type f | wc -l)" "$found")")
done
echo "fuzz: ${seconds} s per target"
printf '  %s\n' "${summary[@]}"
exit $failed
