#!/bin/sh
# `canopy test` from the outside: exit status, output and reports.
#   check.sh CANOPY SOURCE_DIR WORK_DIR CASE [PLUGIN]
set -u
canopy=$1 src=$2 work=$3 case=$4 plugin=${5:-}
fail() { echo "FAILED: $*"; exit 1; }
rm -rf "$work" && mkdir -p "$work"
expect_status() {  # want, got, output file
  [ "$2" -eq "$1" ] || { cat "$3"; fail "exit status $2, expected $1"; }
}
expect_text() {  # file, text
  grep -qF -- "$2" "$1" || { cat "$1"; fail "no \`$2\` in the output"; }
}
case $case in
  examples)
    # Every example's tests pass, two at a time, and the JUnit file says so.
    "$canopy" test -j2 --plugin "$plugin" --junit "$work/junit.xml" --report "$work/r" \
      "$src/examples" > "$work/out" 2>&1
    expect_status 0 $? "$work/out"
    expect_text "$work/out" "0 failed"
    expect_text "$work/junit.xml" 'failures="0" errors="0"'
    [ "$(grep -c '^PASS' "$work/out")" -ge 8 ] || { cat "$work/out"; fail "fewer than 8 tests"; } ;;
  identical)
    # The same tests twice, -j1 and -j2, one of them beside two busy loops: the same reports.
    "$canopy" test -j1 --report "$work/a" "$src/examples/patrol" > "$work/out1" 2>&1
    expect_status 0 $? "$work/out1"
    yes > /dev/null & y1=$!
    yes > /dev/null & y2=$!
    "$canopy" test -j2 --report "$work/b" "$src/examples/patrol" > "$work/out2" 2>&1
    status=$?
    kill $y1 $y2
    expect_status 0 $status "$work/out2"
    for t in two-laps blocked-goal low-battery power-cycle lossy-wifi crossed-restarts planner-restart; do
      d=examples_patrol_tests_$t
      # ${src} may be absolute: the folder name is the test's path made safe.
      a=$(ls -d "$work"/a/*"$d") && b=$(ls -d "$work"/b/*"$d") || fail "no report for $t"
      diff -r "$a" "$b" > "$work/diff" || { cat "$work/diff"; fail "$t: the reports differ"; }
      expect_text "$a/summary.txt" "virtual time, seed 1"
    done ;;
  seed)
    # Another seed is printed in the report (and the run is still the patrol's).
    "$canopy" test --seed 7 --report "$work/r" "$src/examples/patrol/tests/two-laps.test.yaml" \
      > "$work/out" 2>&1
    expect_status 0 $? "$work/out"
    expect_text "$(ls "$work"/r/*/summary.txt)" "seed 7" ;;
  broken)
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/broken-laps.test.yaml" \
      > "$work/out" 2>&1
    expect_status 1 $? "$work/out"
    expect_text "$work/out" "FAIL"
    expect_text "$work/out" "broken-laps.test.yaml:7:5: expectation broken at 50.0 s simulated: every robot completes 10 laps within 50 s"
    expect_text "$work/out" "seen: r1 completed 1 lap, r2 completed 1 lap, r3 completed 1 lap by 50.0 s"
    expect_text "$work/out" "/summary.txt"
    expect_text "$work/out" "/trajectories.svg"
    expect_text "$work/out" "canopy trace --at 50.000s" ;;
  bad-robot)
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-robot.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-robot.test.yaml:4:5: error[T0002]: unknown robot \`r4\`"
    expect_text "$work/out" "note: did you mean \`r1\`?"
    expect_text "$work/out" "bad-robot.test.yaml:5:5: error[T0002]: goal 7 does not exist: the program's goals are 0 to 3" ;;
  bad-time)
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-time.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-time.test.yaml:4:5: error[T0003]: within 150 s is after the run's end (100 s)"
    expect_text "$work/out" "bad-time.test.yaml:5:5: error[T0004]: can never be decided: \`within\` 20 s is not after \`after\` 30 s" ;;
  bad-undecidable)
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-undecidable.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-undecidable.test.yaml:4:5: error[T0004]: can never be decided: the scenario has no power_off event for r3"
    expect_text "$work/out" "bad-undecidable.test.yaml:5:5: error[T0002]: unknown channel of the planner \`/r3/navigat\`"
    expect_text "$work/out" "did you mean \`/r3/navigate\`?" ;;
  bad-keys)
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-keys.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-keys.test.yaml:2:1: error[T0001]: unknown key \`duraton\` in a test file"
    expect_text "$work/out" "did you mean \`duration\`?"
    expect_text "$work/out" "bad-keys.test.yaml:4:5: error[T0001]: unknown expectation \`reachs\`"
    expect_text "$work/out" "did you mean \`reaches\`?"
    expect_text "$work/out" "bad-keys.test.yaml:5:44: error[T0001]: \`RUNING\` is not a node status"
    expect_text "$work/out" "did you mean \`RUNNING\`?" ;;
  bad-events)
    # The test's own events are a scenario, checked against the world and the run's end.
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-events.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-events.test.yaml:4:40: error[S0001]: unknown robot \`r9\`"
    expect_text "$work/out" "note: did you mean \`r1\`?"
    expect_text "$work/out" "bad-events.test.yaml:5:11: warning[S0006]: this battery at 150 s comes after the run's end (100 s)" ;;
  bad-network)
    # A loss burst names a robot the world has, and its loss in whole percents.
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-network.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-network.test.yaml:4:38: error[S0001]: unknown robot \`r7\`"
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-network-loss.test.yaml" \
      > "$work/out2" 2>&1
    expect_status 2 $? "$work/out2"
    expect_text "$work/out2" "events[0].loss: must be whole percents from 0% to 100% (e.g. 30%)" ;;
  bad-yaml)
    "$canopy" test --report "$work/r" "$src/tests/sim/runner/cases/bad-yaml.test.yaml" \
      > "$work/out" 2>&1
    expect_status 2 $? "$work/out"
    expect_text "$work/out" "bad-yaml.test.yaml:4:" ;;
  *) fail "unknown case $case" ;;
esac
echo "ok: $case"
