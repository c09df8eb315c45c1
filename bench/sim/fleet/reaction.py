#!/usr/bin/env python3
"""How fast the planner reacts to a robot's result, from a `canopy sim` report of fleet_bench's
program: for every goal a robot finished, the simulated time from its task server's
RUNNING -> SUCCESS (the robot's transition log) to the planner's client node of that robot
doing the same (the planner's log). Both logs use the run's one clock (every agent's
ScaledClock has the launcher's epoch and speed), so the difference is delivery plus the
planner's reaction: with wake-up ticks it should be far below the planner's 100 ms period.

    bench/sim/fleet/reaction.py BUILD_DIR REPORT_DIR

Prints the count, median, p95 and max in milliseconds of simulated time.
"""
import glob
import os
import re
import subprocess
import sys


def successes(canopy, log, pattern):
    """Times of RUNNING -> SUCCESS of the nodes whose path matches `pattern`, by match group."""
    out = subprocess.run([canopy, "trace", log], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                         text=True).stdout
    found = {}
    for line in out.splitlines():
        parts = line.split()
        if len(parts) < 6 or parts[-3:] != ["RUNNING", "->", "SUCCESS"]:
            continue
        m = pattern.fullmatch(parts[2])
        if m:
            found.setdefault(m.group(1), []).append(float(parts[0]))
    return found


def main():
    build, report = sys.argv[1], sys.argv[2]
    canopy = os.path.join(build, "cli", "canopy")
    # fleet_bench's program: Patrol(r = rK) is the K-th child of the planner's parallel.
    planner = successes(canopy, os.path.join(report, "tpu.trace"),
                        re.compile(r"ParallelAll/Patrol#(\d+)/body/Repeat/ForceSuccess/Sequence/"
                                   r"navigate/navigate"))
    delays = []
    for log in glob.glob(os.path.join(report, "r*.trace")):
        robot = os.path.basename(log)[1:].split(".")[0]
        done = successes(canopy, log, re.compile(r"(Fallback)/navigate")).get("Fallback", [])
        seen = planner.get(robot, [])
        for t in done:
            after = [p for p in seen if p >= t]
            if after:
                delays.append(min(after) - t)
    if not delays:
        raise SystemExit("no goal results paired")
    delays.sort()
    pick = lambda q: delays[min(len(delays) - 1, int(q * len(delays)))] * 1000
    print("goals %d  reaction median %.1f ms  p95 %.1f ms  max %.1f ms (simulated)" % (
        len(delays), pick(0.5), pick(0.95), delays[-1] * 1000))


if __name__ == "__main__":
    main()
