#!/bin/sh
# The naming convention (.clang-tidy, docs/architecture.md "Naming") on every translation unit
# and header of the given parts. Fails on any diagnostic clang-tidy reports, except the one
# clang 14 raises inside ANTLR's own runtime headers (misc/InterpreterDataReader.h), which is
# not canopy's code and which g++ compiles.
#   naming.sh RUN_CLANG_TIDY BUILD_DIR PARTS_REGEX
set -u
run_clang_tidy=$1 build=$2 parts=$3
out=$("$run_clang_tidy" -p "$build" -j 2 -quiet -extra-arg=-Wno-unknown-warning-option \
        "-header-filter=^$parts" "^$parts" 2>&1 | sed 's/\x1b\[[0-9;]*m//g')
found=$(printf '%s\n' "$out" | grep -E ': (warning|error): ' | grep -v '^/usr/include/antlr4-runtime/')
if [ -n "$found" ]; then
  printf '%s\n' "$found"
  echo "style/naming: $(printf '%s\n' "$found" | wc -l) diagnostics" >&2
  exit 1
fi
units=$(printf '%s\n' "$out" | grep -c '^clang-tidy')
echo "style/naming: $units translation units follow the naming convention"
