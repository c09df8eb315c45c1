#!/usr/bin/env bash
# canopy's two set-up commands, for a fresh Debian 12 (bookworm) machine:
#
#   sudo ./setup.sh demo   install what is missing, build, run the patrol on simulated robots
#   sudo ./setup.sh test   install what is missing, build (warnings are errors), run every test
#
# Installing is idempotent: packages already present are skipped, and an
# existing build directory is reused. BUILD_DIR overrides ./build.
set -euo pipefail

cd "$(dirname "$0")"
mode=${1:-}
build=${BUILD_DIR:-build}

packages=(
  cmake ninja-build g++ make pkg-config
  antlr4 libantlr4-runtime-dev uuid-dev          # the .task parser (ANTLR 4.7.2 tool, 4.9 runtime)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools  # DDS between agents
  libompl-dev libeigen3-dev libyaml-cpp-dev      # the simulated fleet (maps in map_server YAML)
  libfmt-dev nlohmann-json3-dev libcli11-dev     # formatting, JSON, command line
  libgtest-dev libbenchmark-dev                  # tests and benchmarks
  libxml2-dev                                    # a real XML parser for the BT.CPP export test
  clang libclang-rt-14-dev clang-format clang-tidy  # the libFuzzer target, formatting, naming
  graphviz                                       # canopy graph
  ccache                                         # cheap rebuilds, CI's clean clone included
  iproute2                                       # network namespaces for the cut-link tests
  libssl-dev libsimdjson-dev                     # bundles: SHA-256 (libcrypto), the manifest
  libboost-dev                                   # canopy monitor's HTTP/WebSocket server (Beast)
  chromium                                       # the monitor's page tested in headless Chromium
)

usage() {
  sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
}

install_missing() {
  local missing=()
  for p in "${packages[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if ((${#missing[@]} == 0)); then
    echo "setup: all ${#packages[@]} packages are installed"
    return
  fi
  echo "setup: installing ${missing[*]}"
  local sudo=""
  ((EUID == 0)) || sudo=sudo
  $sudo apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

build() {
  # ccache keys on paths relative to this checkout, so another clone of it (CI's) hits too.
  export CCACHE_BASEDIR="$PWD" CCACHE_NOHASHDIR=1
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_COMPILER_LAUNCHER=ccache "$@" >/dev/null
  cmake --build "$build" -j"$(nproc)"
}

case "$mode" in
  demo)
    install_missing
    build
    "$build/cli/canopy" check examples/patrol/patrol.task
    "$build/cli/canopy" compile --emit=split examples/patrol/patrol.task
    echo "setup: the paper's experiment on three simulated robots, one lap at 5x real time"
    report=$(mktemp -d "${TMPDIR:-/tmp}/canopy-demo-XXXXXX")
    "$build/cli/canopy" sim examples/patrol/patrol.task --laps 1 --speed 5 --report "$report"
    echo "setup: the run's report is $report/summary.txt; its picture is $report/trajectories.svg"
    ;;
  test)
    install_missing
    build -DCANOPY_WERROR=ON
    echo "setup: checking that every .task file is formatted"
    "$build/cli/canopy" fmt --check examples/*/*.task stdlib/std/*.task
    # Deterministic: regression inputs, seeds, then a fixed run count from a fixed seed (no more
    # CPU than the 60 + 60 + 30 s this took before). Long random runs are on demand, and what they
    # find becomes a regression input: tests/fuzz/run.sh SECONDS [WHICH] (docs/fuzzing.md).
    echo "setup: fuzzing the front end, the tree reader and engine, and the manifest reader"
    tests/fuzz/run.sh ci frontend
    tests/fuzz/run.sh ci tree
    tests/fuzz/run.sh ci manifest
    ctest --test-dir "$build" --output-on-failure -j"$(nproc)"
    ;;
  *) usage ;;
esac
