#!/usr/bin/env bash
# Runs `canopy check` on every input the fuzzer once broke on. Each must end
# without a signal, with exit status 0 or 1 (clean or diagnosed), in under
# 5 s, with at most 64 KB on stderr.
#
#   check_regressions.sh CANOPY DIR
set -uo pipefail

canopy=${1:?usage: check_regressions.sh CANOPY DIR}
dir=${2:?usage: check_regressions.sh CANOPY DIR}
shopt -s nullglob
files=("$dir"/*.task)
if [[ ${#files[@]} -eq 0 ]]; then
  echo "no regression inputs in $dir" >&2
  exit 1
fi

failed=0
err=$(mktemp)
trap 'rm -f "$err"' EXIT
for f in "${files[@]}"; do
  timeout -s KILL 5 "$canopy" check "$f" >/dev/null 2>"$err"
  status=$?
  size=$(stat -c %s "$err")
  if [[ $status -gt 1 || $size -gt 65536 ]]; then
    failed=1
    echo "FAIL: $canopy check $f: exit status $status (137 = killed after 5 s," \
      "above 128 = signal), stderr $size bytes" >&2
    head -c 2000 "$err" >&2
  fi
done
[[ $failed -eq 0 ]] && echo "${#files[@]} regression inputs checked"
exit $failed
