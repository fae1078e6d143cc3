#!/usr/bin/env bash
# Issue 18's check of the Debian package, as a lab's PC would get it: build the .deb with CPack,
# check that every package its Depends names is a Debian package (installed here, as the build
# needed them), unpack it into a scratch root (dpkg -x), then, with the source tree hidden behind
# an empty private mount (no fallback to the build's source folder) and from a folder outside it,
# run the installed binary: --version, `gui --help`, the bash completion, the man page, and
# `loupe run --procedure peg002`, whose session and summary must record the version.
# Usage: installed_package_test.sh BUILD_DIR SOURCE_DIR. Exit 77 (skipped) only where no private
# mount can be made (neither root nor user namespaces).
set -euo pipefail
build=$(realpath "$1")
src=$(realpath "$2")
scratch=$(mktemp -d "${TMPDIR:-/tmp}/loupe-package-test.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
case "$scratch/" in "$src"/*) echo "the scratch folder must lie outside the source tree"; exit 1 ;; esac

step() { echo "== $*"; }
fail() { echo "FAIL: $*"; exit 1; }

step "packaging (cpack)"
cpack --config "$build/CPackConfig.cmake" -B "$scratch/pkg" -G DEB > "$scratch/cpack.log" 2>&1 ||
  { cat "$scratch/cpack.log"; fail "cpack failed"; }
debs=("$scratch"/pkg/loupe_*_amd64.deb)
[[ -f ${debs[0]} ]] || fail "no loupe_<version>_amd64.deb in $scratch/pkg"
deb=${debs[0]}
echo "$(basename "$deb"): $(du -h "$deb" | cut -f1)"

step "Depends"
depends=$(dpkg-deb -f "$deb" Depends)
echo "$depends"
for lib in libopencv libembree libassimp libglfw libaravis libegl-mesa0 libgl1-mesa-dri; do
  [[ $depends == *"$lib"* ]] || fail "Depends names no $lib"
done
# Every alternative group must be satisfiable by a package installed here.
IFS=',' read -ra groups <<< "$depends"
for g in "${groups[@]}"; do
  ok=0
  IFS='|' read -ra alts <<< "$g"
  for alt in "${alts[@]}"; do
    name=$(echo "$alt" | sed -E 's/\(.*\)//; s/:any//; s/[[:space:]]//g')
    if dpkg-query -W -f='${Status}' "$name" 2>/dev/null | grep -q "install ok installed"; then ok=1; fi
  done
  ((ok)) || fail "Depends group '$g' names no installed Debian package"
done

step "unpacking (dpkg -x)"
root="$scratch/root"
dpkg -x "$deb" "$root"
for f in usr/bin/loupe usr/share/loupe/benches/paper002.json usr/share/loupe/models/mating_rod.glb \
         usr/share/man/man1/loupe.1 usr/share/bash-completion/completions/loupe usr/share/doc/loupe/README.md; do
  [[ -e "$root/$f" ]] || fail "the package lacks /$f"
done

# The rest runs in a private mount namespace where the source tree (and the build inside it) is
# an empty tmpfs.
cat > "$scratch/installed.sh" <<'INNER'
set -euo pipefail
root=$1 src=$2 work=$3
fail() { echo "FAIL: $*"; exit 1; }
mount -t tmpfs loupe-hidden "$src"
[[ -z $(ls -A "$src") ]] || fail "the source tree is still visible"
unset LOUPE_ASSET_DIR LOUPE_SOURCE_DIR LOUPE_SHADER_DIR
mkdir -p "$work" && cd "$work"
loupe=$root/usr/bin/loupe

echo "== loupe --version"
version=$("$loupe" --version)
echo "$version"
[[ $version =~ ^loupe\ [0-9]+\.[0-9]+\.[0-9]+\ \(git\ [0-9a-z-]+\)$ ]] || fail "unexpected --version: $version"

echo "== loupe gui --help"
"$loupe" gui --help | grep -q -- "--wizard" || fail "gui --help lacks --wizard"

echo "== bash completion"
completions=$(bash -c 'source "$1"; COMP_WORDS=(loupe ca); COMP_CWORD=1; _loupe; echo "${COMPREPLY[*]}";
                       COMP_WORDS=(loupe run --pro); COMP_CWORD=2; _loupe; echo "${COMPREPLY[*]}"' \
              _ "$root/usr/share/bash-completion/completions/loupe")
echo "$completions"
[[ $completions == *"calib"* && $completions == *"camera"* && $completions == *"--procedure"* ]] ||
  fail "the completion does not complete subcommands and options"

echo "== man page"
grep -q '^\.SS "loupe run"' "$root/usr/share/man/man1/loupe.1" || fail "the man page has no loupe run section"

echo "== loupe run --procedure peg002 --out out (installed data only)"
"$loupe" run --procedure peg002 --out out
commit=${version#*git }
commit=${commit%)}
python3 - "$work/out" "$commit" "$root" <<'PY'
import json, sys, pathlib
out, commit, root = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3]
summary = json.loads((out / "summary.json").read_text())
assert summary["success"], "peg002 did not succeed"
assert summary["loupe"]["git_commit"] == commit, summary["loupe"]
sessions = list(out.glob("*/session.json"))
assert sessions, "no session folder"
for s in sessions:
    m = json.loads(s.read_text())
    assert m["loupe"]["git_commit"] == commit, (s, m.get("loupe"))
    # the bench came from the package's data, not from anywhere else
    assert str(m["bench_source"]).startswith(root + "/usr/share/loupe/"), m["bench_source"]
print("summary and", len(sessions), "session(s) record loupe", summary["loupe"])
PY
grep -q "Made by loupe" out/report.html || fail "report.html does not name the build"
INNER

step "running the installed loupe with the source tree hidden"
if [[ $(id -u) -eq 0 ]] && unshare --mount --propagation private true 2>/dev/null; then
  unshare --mount --propagation private bash "$scratch/installed.sh" "$root" "$src" "$scratch/work"
elif unshare --user --map-root-user --mount true 2>/dev/null; then
  unshare --user --map-root-user --mount bash "$scratch/installed.sh" "$root" "$src" "$scratch/work"
else
  echo "SKIPPED: cannot make a private mount namespace here (not root, no user namespaces)"
  exit 77
fi
echo "PASS"
