#!/usr/bin/env bash
# Fuzzes for SECONDS: configures build-fuzz with clang and the sanitizers, builds only the fuzz
# target, seeds a corpus and runs libFuzzer. Exits non-zero on any crash, leak, timeout or
# out-of-memory, printing the reproducer's path.
#
#   tests/fuzz/run.sh 60            the front end (frontend_fuzzer): every .task file as seed
#   tests/fuzz/run.sh 60 tree       the tree reader and engine (tree_fuzzer): every .tree file
#   tests/fuzz/run.sh 60 manifest   the manifest reader (manifest_fuzzer): every .json file
#
# A reproducer replays with: build-fuzz/tests/fuzz/<target> FILE
# Keep small front-end ones as tests/fuzz/regressions/NAME.task (checked by ctest), tree ones
# and manifest ones as tests/fuzz/regressions/NAME.tree / NAME.json (replayed here under the
# sanitizers).
set -euo pipefail

seconds=${1:?usage: tests/fuzz/run.sh SECONDS [frontend|tree|manifest]}
which=${2:-frontend}
case $which in
  frontend) target=frontend_fuzzer ext=task dict=task.dict ;;
  tree) target=tree_fuzzer ext=tree dict=tree.dict ;;
  manifest) target=manifest_fuzzer ext=json dict=manifest.dict ;;
  *) echo "usage: tests/fuzz/run.sh SECONDS [frontend|tree|manifest]" >&2; exit 2 ;;
esac
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
build=${CANOPY_FUZZ_BUILD:-$root/build-fuzz}
sanitize="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined"

# tests/ (and with it tests/fuzz/) is only added when CANOPY_TESTS is on, so
# the tests are configured here but only the fuzz target is built.
mkdir -p "$build"
export CCACHE_BASEDIR="$root" CCACHE_NOHASHDIR=1
CC=clang CXX=clang++ CXXFLAGS="$sanitize -fno-omit-frame-pointer" \
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_COMPILER_LAUNCHER="$(command -v ccache || true)" \
  -DCANOPY_FUZZ=ON -DCANOPY_TESTS=ON -DCANOPY_BENCH=OFF >"$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; exit 2; }
cmake --build "$build" -j2 --target "$target"

seeds=$build/fuzz-seeds
corpus=$build/fuzz-corpus
artifacts=$build/fuzz-artifacts
rm -rf "$seeds" "$artifacts"
mkdir -p "$seeds" "$corpus-$which" "$artifacts"
n=0
while IFS= read -r -d '' f; do
  cp "$f" "$seeds/seed-$n.$ext"
  n=$((n + 1))
done < <(find "$root/examples" "$root/stdlib/std" "$root/tests" -name "*.$ext" -type f \
  -not -path '*/tests/fuzz/regressions/*' -print0)
echo "fuzz: $target, $n seed files, running for $seconds s"

# Under the sanitizers, first replay every input that once broke it: `canopy check` in ctest
# cannot see a use-after-free, ASan can.
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
shopt -s nullglob
regressions=("$root"/tests/fuzz/regressions/*."$ext")
shopt -u nullglob
if [[ ${#regressions[@]} -gt 0 ]]; then
  if ! "$build/tests/fuzz/$target" -artifact_prefix="$artifacts/" "${regressions[@]}" \
    >"$build/fuzz-regressions.log" 2>&1; then
    cat "$build/fuzz-regressions.log" >&2
    echo "fuzz: FAILED: a committed regression input breaks $target again" >&2
    exit 1
  fi
  echo "fuzz: ${#regressions[@]} regression inputs replayed under the sanitizers"
  cp "${regressions[@]}" "$seeds/"
fi

# libFuzzer prints a line per new input; keep it in a log, show its end.
status=0
"$build/tests/fuzz/$target" "$corpus-$which" "$seeds" \
  -dict="$root/tests/fuzz/$dict" -max_total_time="$seconds" -max_len=65536 -timeout=5 \
  -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/" \
  >"$build/fuzz.log" 2>&1 || status=$?
grep -E '^stat::(number_of_executed_units|peak_rss_mb|new_units_added)' "$build/fuzz.log" || true

found=$(find "$artifacts" -type f)
if [[ $status -ne 0 || -n $found ]]; then
  tail -n 60 "$build/fuzz.log" >&2
  echo "fuzz: FAILED (libFuzzer exit status $status; full log: $build/fuzz.log)" >&2
  for f in $found; do echo "fuzz: reproducer: $f" >&2; done
  exit 1
fi
echo "fuzz: no crash, leak or timeout in $seconds s"
