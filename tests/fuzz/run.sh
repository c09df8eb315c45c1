#!/usr/bin/env bash
# Configures build-fuzz with clang and the sanitizers, builds only the fuzz target, replays the
# committed regression inputs, then fuzzes. Exits non-zero on any crash, leak, timeout or
# out-of-memory, printing the reproducer's path. Two modes (docs/fuzzing.md):
#
#   tests/fuzz/run.sh ci [frontend|tree|manifest]
#       What CI runs (setup.sh test): deterministic. The regression inputs, then the seed corpus
#       (every .task/.tree/.json file of the repository) in a fresh corpus directory, then a
#       fixed number of mutations from a fixed seed (-seed=1, -runs=N per target, no time
#       limit: a limit would cut the run wherever the machine's load puts it): the same binary
#       and the same files give the same inputs, so a submission fails only on what it
#       changed, never on a new random finding.
#   tests/fuzz/run.sh SECONDS [frontend|tree|manifest]
#       Exploration, on demand: a random seed for SECONDS, keeping the corpus it grows in
#       build-fuzz/fuzz-corpus-<which>. Run it long and at low priority (nice -n 19); what it
#       finds becomes a regression input, and its CPU time goes into docs/fuzzing.md.
#
#   frontend (frontend_fuzzer): the front end, every .task file as seed
#   tree     (tree_fuzzer): the tree reader and engine, every .tree file
#   manifest (manifest_fuzzer): the manifest reader, every .json file
#
# A reproducer replays with: build-fuzz/tests/fuzz/<target> FILE
# Keep small front-end ones as tests/fuzz/regressions/NAME.task (checked by ctest), tree ones
# and manifest ones as tests/fuzz/regressions/NAME.tree / NAME.json (replayed here under the
# sanitizers, in both modes).
set -euo pipefail

usage="usage: tests/fuzz/run.sh ci|SECONDS [frontend|tree|manifest]"
mode=${1:?$usage}
which=${2:-frontend}
# CI's fixed budget per target: runs from seed 1, sized to about the CPU time CI spent before
# (60 + 60 + 30 s; docs/fuzzing.md has the measured rates). A loaded machine takes longer over
# the same inputs rather than running fewer.
case $which in
  frontend) target=frontend_fuzzer ext=task dict=task.dict ci_runs=30000 ;;
  tree) target=tree_fuzzer ext=tree dict=tree.dict ci_runs=300000 ;;
  manifest) target=manifest_fuzzer ext=json dict=manifest.dict ci_runs=450000 ;;
  *) echo "$usage" >&2; exit 2 ;;
esac
if [[ $mode == ci ]]; then
  ci=1
elif [[ $mode =~ ^[0-9]+$ ]]; then
  ci=0 seconds=$mode
else
  echo "$usage" >&2
  exit 2
fi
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
if [[ $ci -eq 1 ]]; then
  corpus=$build/fuzz-ci-corpus  # fresh every time: what an earlier run grew must not count
  rm -rf "$corpus-$which"
fi
rm -rf "$seeds" "$artifacts"
mkdir -p "$seeds" "$corpus-$which" "$artifacts"
n=0
while IFS= read -r -d '' f; do
  cp "$f" "$seeds/seed-$n.$ext"
  n=$((n + 1))
done < <(find "$root/examples" "$root/stdlib/std" "$root/tests" -name "*.$ext" -type f \
  -not -path '*/tests/fuzz/regressions/*' -print0)
if [[ $ci -eq 1 ]]; then
  echo "fuzz: $target, $n seed files, then $ci_runs runs from seed 1"
else
  echo "fuzz: $target, $n seed files, running for $seconds s"
fi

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
# -timeout is generous: on a loaded host a niced run can be starved for seconds, and a slow
# input must not pass for a hang (a 5 s limit did, once: docs/fuzzing.md).
if [[ $ci -eq 1 ]]; then
  budget=(-seed=1 -runs="$ci_runs" -timeout=25)
else
  budget=(-max_total_time="$seconds" -timeout=25)
fi
# Its CPU time, not its wall time, is what docs/fuzzing.md counts (a shared host stretches the
# wall time, and a niced run gets a fraction of a core).
TIMEFORMAT="fuzz: $target used %U s user + %S s system CPU in %R s"
time "$build/tests/fuzz/$target" "$corpus-$which" "$seeds" \
  -dict="$root/tests/fuzz/$dict" "${budget[@]}" -max_len=65536 \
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
if [[ $ci -eq 1 ]]; then
  echo "fuzz: no crash, leak or timeout in the regression inputs, the seeds and $ci_runs runs"
else
  echo "fuzz: no crash, leak or timeout in $seconds s"
fi
