#!/usr/bin/env bash
# Runs one golden test: a .task input beside its expected outputs.
#
#   golden.sh CANOPY STAGE DIR NAME
#
# STAGE is an --emit stage (ast, split, dot, ...): expected DIR/NAME.STAGE is
# the exact stdout of `canopy compile --emit=STAGE NAME.task`. STAGE `errors`:
# expected DIR/NAME.stderr and DIR/NAME.status are the stderr and exit status
# of `canopy check --color=never NAME.task`. STAGE `btcpp-xml`: expected
# DIR/NAME.btcpp-xml is every DIR/<host>.xml of `canopy compile --emit=btcpp-xml
# NAME.task -o DIR`, each after a `==> <host>.xml <==` line (standard output
# takes one host's document only). Commands run inside DIR, so paths print as
# `NAME.task`.
#
# CANOPY_UPDATE_GOLDEN=1 rewrites the expected files instead of comparing
# (never in CI: review the diff before committing).
set -uo pipefail
canopy=$1 stage=$2 dir=$3 name=$4
cd "$dir" || exit 2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if [[ $stage == errors ]]; then
  "$canopy" check --color=never "$name.task" >/dev/null 2>"$tmp/$name.stderr"
  echo $? >"$tmp/$name.status"
  outputs=("$name.stderr" "$name.status")
else
  if [[ $stage == btcpp-xml ]]; then
    "$canopy" compile --emit=btcpp-xml "$name.task" -o "$tmp/xml" >/dev/null 2>"$tmp/stderr"
    status=$?
    for f in "$tmp"/xml/*.xml; do
      [[ -f $f ]] && printf '==> %s <==\n' "${f##*/}" && cat "$f"
    done >"$tmp/$name.$stage"
  else
    "$canopy" compile --emit="$stage" "$name.task" >"$tmp/$name.$stage" 2>"$tmp/stderr"
    status=$?
  fi
  if ((status != 0)); then
    echo "golden: canopy compile --emit=$stage $name.task exited with $status:"
    cat "$tmp/stderr"
    exit 1
  fi
  outputs=("$name.$stage")
fi

if [[ ${CANOPY_UPDATE_GOLDEN:-} == 1 ]]; then
  for f in "${outputs[@]}"; do cp "$tmp/$f" "$f"; done
  echo "golden: updated ${outputs[*]} in $dir"
  exit 0
fi

failed=0
for f in "${outputs[@]}"; do
  if [[ ! -f $f ]]; then
    echo "golden: $dir/$f is missing; create it with"
    echo "  CANOPY_UPDATE_GOLDEN=1 ctest --test-dir BUILD -R 'golden/$stage/$name\$'"
    echo "and review it before committing."
    failed=1
  elif ! diff -u -a --label "expected $f" --label "actual $f" "$f" "$tmp/$f"; then
    failed=1
  fi
done
exit $failed
