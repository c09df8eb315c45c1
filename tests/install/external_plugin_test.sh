#!/bin/sh
# Builds on canopy from outside its tree, as a team with its own robot does (README "Your own
# robot's nodes"), from the installed tree alone:
#
#   1. cmake --install BUILD --prefix WORK/prefix
#   2. the installed programs run from there (their RUNPATH is $ORIGIN-relative) and print the
#      project's version
#   3. canopy.pc names the prefix's headers; the installed examples/external-plugin configures with find_package(canopy 0.2) and builds,
#      writing its node manifest
#   4. its program checks cleanly against that manifest, and not without it
#   5. `canopy sim --nodes --plugin` runs it for a lap: both robots reached every station, and the
#      plugin's nodes ran on each (their transitions in the trace, their message in the log)
#
# usage: external_plugin_test.sh BUILD WORK CMAKE CXX VERSION DOMAIN LIBDIR
set -eu
build=$1 work=$2 cmake=$3 cxx=$4 version=$5 domain=$6 libdir=$7

fail() {
  echo "FAIL: $*" >&2
  exit 1
}
step() {
  echo "== $* ($(date +%T))"
}
# Runs a command with its output in WORK/NAME.log, shown only if it fails.
logged() {
  name=$1
  shift
  "$@" > "$work/$name.log" 2>&1 || {
    cat "$work/$name.log"
    fail "$name: $*"
  }
}

rm -rf "$work"
mkdir -p "$work"
prefix=$work/prefix
example=$prefix/share/canopy/examples/external-plugin
canopy=$prefix/bin/canopy

step "install into $prefix"
logged install "$cmake" --install "$build" --prefix "$prefix"
for f in bin/canopy bin/canopy-agent lib/canopy/libcanopy_nav_sim.so include/canopy/engine/registry.h \
  include/canopy/format/version.h "$libdir/cmake/canopy/canopyConfig.cmake" "$libdir/pkgconfig/canopy.pc" \
  share/canopy/examples/patrol/patrol.task; do
  [ -e "$prefix/$f" ] || fail "not installed: $f"
done

step "the installed programs use the installed libraries and say $version"
for program in bin/canopy bin/canopy-agent lib/canopy/libcanopy_nav_sim.so; do
  ldd "$prefix/$program" > "$work/ldd.log" 2>&1 || fail "ldd $program"
  grep -q "libcanopy_engine.so.0.2 => $prefix/" "$work/ldd.log" || {
    cat "$work/ldd.log"
    fail "$program does not find libcanopy_engine.so.0.2 under $prefix"
  }
  ! grep -Eq "=> $build/(format|engine|transport)/" "$work/ldd.log" ||
    fail "$program loads a library from the build tree"
done
[ "$("$canopy" --version)" = "canopy $version" ] || fail "canopy --version: $("$canopy" --version)"
[ "$("$prefix/bin/canopy-agent" --version)" = "canopy-agent $version" ] ||
  fail "canopy-agent --version: $("$prefix/bin/canopy-agent" --version)"

step "pkg-config describes the prefix"
export PKG_CONFIG_PATH="$prefix/$libdir/pkgconfig"
[ "$(pkg-config --modversion canopy)" = "$version" ] || fail "canopy.pc: $(pkg-config --modversion canopy)"
cflags=$(pkg-config --cflags canopy)
includedir=$(echo "$cflags" | sed -n 's/.*-I\([^ ]*\).*/\1/p')
[ -f "$includedir/canopy/engine/registry.h" ] || fail "canopy.pc's -I has no registry.h: $cflags"

step "configure and build $example against the prefix"
launcher=
if command -v ccache > /dev/null; then launcher=-DCMAKE_CXX_COMPILER_LAUNCHER=ccache; fi
logged configure "$cmake" -S "$example" -B "$work/plugin" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_CXX_COMPILER="$cxx" $launcher
grep -q "canopy_DIR:PATH=$prefix/$libdir/cmake/canopy" "$work/plugin/CMakeCache.txt" ||
  fail "find_package(canopy) found another canopy: $(grep canopy_DIR "$work/plugin/CMakeCache.txt")"
logged build "$cmake" --build "$work/plugin"
plugin=$work/plugin/liblift_nodes.so
manifest=$work/plugin/nodes.json
[ -f "$plugin" ] || fail "no $plugin"
[ -f "$manifest" ] || fail "the build wrote no manifest $manifest"
for node in RaiseLift LowerLift LiftAt; do
  grep -q "\"name\": \"$node\"" "$manifest" || fail "$node is not in $manifest"
done

program=$example/programs/lift-round.task
step "check $program against the manifest"
out=$("$canopy" check --color=never --nodes "$manifest" "$program" 2>&1) || fail "canopy check: $out"
[ -z "$out" ] || fail "canopy check is not clean: $out"
if out=$("$canopy" check --color=never "$program" 2>&1); then
  fail "the program checks without the manifest"
fi
echo "$out" | grep -q 'error\[E0100\]: unknown name `RaiseLift`' || fail "without the manifest: $out"

step "one lap in canopy sim with the plugin (domain $domain)"
report=$work/report
logged sim timeout 240 "$canopy" sim "$program" --nodes "$manifest" --plugin "$plugin" --laps 1 --speed 5 \
  --domain "$domain" --report "$report"
for robot in l1 l2; do
  "$canopy" trace "$report/$robot.trace" > "$work/$robot.trace.txt" 2>&1 ||
    fail "canopy trace $robot: $(cat "$work/$robot.trace.txt")"
  grep -Eq " $robot +[^ ]*/RaiseLift +RUNNING -> SUCCESS" "$work/$robot.trace.txt" || {
    cat "$work/$robot.trace.txt"
    fail "$robot's RaiseLift never succeeded"
  }
  grep -q "lift: $robot raised its lift to 0.40 m" "$report/logs/$robot.stderr" ||
    fail "$robot's plugin did not lift: $(cat "$report/logs/$robot.stderr")"
done
[ "$(grep -Eo '"laps": *[1-9]' "$report/summary.json" | wc -l)" -eq 2 ] ||
  fail "not both robots did a lap: $(cat "$report/summary.json")"
step "passed"
