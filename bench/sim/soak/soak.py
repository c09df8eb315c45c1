#!/usr/bin/env python3
"""The soak (issue 17 §5): N robots patrolling their own squares of an empty hall (the fleet of
bench/sim/fleet/fleet_bench.py) for a simulated stretch, in process through `canopy test`, with a
random fault schedule drawn from a seed: power cycles of robots, loss bursts on the whole fleet's
links or on one robot's, and one planner restart.

    bench/sim/soak/soak.py BUILD_DIR [--robots 30] [--minutes 60] [--seed 1] [--work DIR]

The test it writes expects no collision and, of every robot, each of its goals reached after the
robot's last fault (every goal eventually reached). After the run it checks the rest of the
outcome: `canopy test` did not crash (exit status 0 or 1, never a signal), every transition log
reads (`canopy trace` exits 0 without a warning), and no robot took the same goal id twice (its
logs' START commands). Prints the numbers as one JSON object; exit status 0 when the outcome is
0 crashes, 0 collisions, 0 unreadable logs, every goal reached, no goal twice.

The same script with --minutes 4 is the ctest `canopy-test/soak-short` (label test): the same
fault mix, scaled to the stretch.

    bench/sim/soak/soak.py BUILD_DIR --dds [--loss 10] [--robots 30] [--minutes 5]

runs the same fleet and the same fault schedule over DDS instead: `canopy sim` at speed 1, every
agent a process on Fast DDS's lossy test transport (`--network-profile loss=N%` for the whole run,
through bench/faults/loss_patrol.py's agent wrapper) in a network namespace of its own; canopy
sim applies the power cycles (the planner's too) and the loss bursts on top (docs/simulator.md).
The outcome is checked the same way (no crash: every agent's exit; no collision; every log
reads; no goal id twice; each robot's goals reached after its last fault, from the events log).
Needs root.
"""
import argparse
import glob
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "fleet"))
sys.path.insert(0, os.path.join(HERE, "..", "..", "faults"))
sys.path.insert(0, os.path.join(HERE, "..", ".."))
import fleet_bench  # noqa: E402  (the fleet's program, world and map)
import loss_patrol  # noqa: E402  (the transition log reader)
import netns  # noqa: E402  (bench/netns.py)

# The fault mix, per simulated minute of the run (the whole run draws from the seed).
POWER_CYCLES_PER_ROBOT_HOUR = 2.0
BURSTS_PER_MINUTE = 0.5
SETTLE = 120.0  # seconds after a robot's last fault for each of its goals to be reached


def schedule(rng, robots, seconds):
    """The fault events (scenario format) and each robot's last fault time."""
    events, last = [], {r: 0.0 for r in robots}
    window = seconds - SETTLE - 30.0  # every fault is over by then
    for r in robots:
        n = max(1, round(POWER_CYCLES_PER_ROBOT_HOUR * seconds / 3600.0 * rng.uniform(0.5, 1.5)))
        starts = sorted(rng.uniform(10.0, window - 30.0) for _ in range(n))
        busy_until = 0.0
        for at in starts:
            at = max(at, busy_until + 5.0)
            off = rng.uniform(3.0, 30.0)
            if at + off > window:
                break
            events.append({"at": round(at, 3), "type": "power_off", "robot": r})
            events.append({"at": round(at + off, 3), "type": "power_on", "robot": r})
            busy_until = at + off
            last[r] = max(last[r], at + off)
    for _ in range(max(2, round(BURSTS_PER_MINUTE * seconds / 60.0))):
        at = rng.uniform(5.0, window - 20.0)
        if rng.random() < 0.4:
            loss, length, robot = rng.choice([10, 20, 30]), rng.uniform(10.0, 60.0), None
        else:
            loss, length = rng.choice([10, 30, 50, 100]), rng.uniform(2.0, 20.0)
            robot = rng.choice(robots)
        e = {"at": round(at, 3), "type": "network", "loss": "%d%%" % loss,
             "for": round(length, 3)}
        if robot:
            e["robot"] = robot
        events.append(e)
        for r in ([robot] if robot else robots):
            last[r] = max(last[r], at + length)
    at = rng.uniform(window * 0.3, window * 0.7)
    events.append({"at": round(at, 3), "type": "power_off", "robot": "tpu"})
    events.append({"at": round(at + 5.0, 3), "type": "power_on", "robot": "tpu"})
    for r in robots:
        last[r] = max(last[r], at + 5.0)
    events.sort(key=lambda e: e["at"])
    return events, last


def flow(d):
    parts = []
    for k, v in d.items():
        parts.append("%s: %s" % (k, v))
    return "{ " + ", ".join(parts) + " }"


def write_test(folder, robots, centres, events, last, seconds):
    lines = ["test: soak, %d robots, %d s, power cycles, loss bursts, a planner restart"
             % (len(robots), seconds), "program: fleet.task", "world: world.yaml",
             "duration: %ds" % seconds, "events:"]
    lines += ["  - " + flow(e) for e in events]
    lines += ["expect:", "  - no_collision: true"]
    for r, (cx, cy) in zip(robots, centres):
        for x, y in fleet_bench.corners(cx, cy):
            lines.append("  - reaches: { robot: %s, goal: [%.2f, %.2f], after: %.3fs, within: %.3fs }"
                         % (r, x, y, last[r], last[r] + SETTLE))
    with open(os.path.join(folder, "soak.test.yaml"), "w") as f:
        f.write("\n".join(lines) + "\n")


def check_logs(canopy, report):
    unreadable, twice, goals = [], 0, 0
    for path in sorted(glob.glob(os.path.join(report, "*.trace"))):
        out = subprocess.run([canopy, "trace", path], capture_output=True, text=True)
        if out.returncode != 0 or "warning" in out.stderr:
            unreadable.append("%s: %s" % (os.path.basename(path), out.stderr.strip()))
    taken = {}
    for path in glob.glob(os.path.join(report, "r*.trace")):
        host, messages = loss_patrol.read_trace(path)
        for _t, event, kind, channel, goal in messages:
            if event == loss_patrol.RECEIVED_COMMAND and kind == loss_patrol.START:
                taken.setdefault(channel, []).append(goal)
    for ids in taken.values():
        goals += len(ids)
        twice += len(ids) - len(set(ids))
    return unreadable, twice, goals


def run_dds(a, folder, robots, events, last_fault, corners_of):
    """The soak over DDS (--dds); returns the result and whether the outcome holds."""
    canopy_dir = loss_patrol.scratch_canopy(a.build, a.loss)
    with open(os.path.join(folder, "scenario.yaml"), "w") as f:
        f.write("events:\n" + "".join("  - " + flow(e) + "\n" for e in events))
    report = os.path.join(folder, "report")
    shutil.rmtree(report, ignore_errors=True)
    with netns.namespace("canopy_soak") as ns:
        load = os.getloadavg()[0]
        began = time.monotonic()
        out = subprocess.run(
            ["ip", "netns", "exec", ns, os.path.join(canopy_dir, "canopy"), "sim",
             os.path.join(folder, "fleet.task"), "--world", os.path.join(folder, "world.yaml"),
             "--scenario", os.path.join(folder, "scenario.yaml"), "--speed", "1", "--duration",
             "%ds" % int(a.minutes * 60), "--lease", "2s", "--domain", "194", "--report", report],
            capture_output=True, text=True)
        wall = time.monotonic() - began
    summary = json.load(open(os.path.join(report, "summary.json")))
    unreadable, twice, goals = check_logs(os.path.join(a.build, "cli", "canopy"), report)
    reached = {}
    for line in open(os.path.join(report, "events.log")):
        parts = line.split()
        if len(parts) >= 5 and parts[2] == "goal_reached":
            x, y = float(parts[3].strip("(,")), float(parts[4].strip(")"))
            reached.setdefault(parts[1], []).append((float(parts[0]), x, y))
    missing = []
    for r in robots:
        for x, y in corners_of[r]:
            if not any(t >= last_fault[r] and abs(gx - x) < 0.3 and abs(gy - y) < 0.3
                       for t, gx, gy in reached.get(r, [])):
                missing.append("%s (%.2f, %.2f) after %.1f s" % (r, x, y, last_fault[r]))
    # SIGKILL is the launcher's (a power cut, or an agent that did not stop in time: counted
    # apart); any other signal, or an exit status other than 0, is a crash.
    crashed = [p["host"] + ": " + p["exit"] for p in summary["processes"]
               if p["exit"] != "exit status 0" and p["exit"] != "killed by Killed"]
    collisions = sum(1 for c in summary.get("closest_approach", [])
                     if c["distance"] < c["min_allowed"])
    result = {
        "dds": True, "robots": a.robots, "loss": a.loss, "simulated_s": summary["sim_time_s"],
        "exit": out.returncode,
        "power_cycles": sum(1 for e in events if e["type"] == "power_off" and e["robot"] != "tpu"),
        "planner_restarts": sum(1 for e in events if e["type"] == "power_off"
                                and e["robot"] == "tpu"),
        "loss_bursts": sum(1 for e in events if e["type"] == "network"),
        "exits": sorted({p["exit"] for p in summary["processes"]}), "crashed": crashed,
        "killed_at_stop": sum(1 for p in summary["processes"] if p.get("killed_at_stop")),
        "client_failures": len(summary.get("client_failures", [])),
        "goals_reached": sum(len(v) for v in reached.values()), "goals_taken": goals,
        "goals_twice": twice, "goals_missing": missing, "collisions": collisions,
        "logs": len(glob.glob(os.path.join(report, "*.trace"))), "unreadable_logs": unreadable,
        "wall_s": round(wall, 1), "load_before": round(load, 1),
        "load_after": round(os.getloadavg()[0], 1), "report": report,
    }
    ok = (out.returncode == 0 and not crashed and not unreadable and twice == 0
          and collisions == 0 and not missing)
    if out.returncode != 0:
        print(out.stdout[-3000:] + out.stderr[-2000:], file=sys.stderr)
    return result, ok


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("--robots", type=int, default=30)
    p.add_argument("--minutes", type=float, default=60.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--work", help="folder for the fleet, the test and the report (default: new)")
    p.add_argument("--dds", action="store_true", help="over DDS with canopy sim (see above)")
    p.add_argument("--loss", type=int, default=10, help="--dds: the agents' loss, percent")
    a = p.parse_args()
    a.build = os.path.abspath(a.build)
    canopy = os.path.join(a.build, "cli", "canopy")
    folder = a.work or tempfile.mkdtemp(prefix="canopy-soak-")
    os.makedirs(folder, exist_ok=True)
    seconds = int(a.minutes * 60)
    cols, rows, centres = fleet_bench.squares(a.robots)
    fleet_bench.write_map(folder, cols, rows)
    fleet_bench.write_program(folder, a.robots, centres)
    robots = ["r%d" % (i + 1) for i in range(a.robots)]
    events, last = schedule(random.Random(a.seed), robots, seconds)
    write_test(folder, robots, centres, events, last, seconds)
    if a.dds:
        corners_of = {r: fleet_bench.corners(cx, cy) for r, (cx, cy) in zip(robots, centres)}
        result, ok = run_dds(a, folder, robots, events, last, corners_of)
        print(json.dumps(result))
        sys.exit(0 if ok else 1)
    report = os.path.join(folder, "report")
    shutil.rmtree(report, ignore_errors=True)  # a rerun's logs only
    load = os.getloadavg()[0]
    began = time.monotonic()
    out = subprocess.run([canopy, "test", "--report", report,
                          os.path.join(folder, "soak.test.yaml")], capture_output=True, text=True)
    wall = time.monotonic() - began
    crashed = out.returncode not in (0, 1)
    [run_dir] = [d for d in glob.glob(os.path.join(report, "*")) if os.path.isdir(d) and
                 os.path.basename(d) != "bundles"] or [report]
    unreadable, twice, goals = check_logs(canopy, run_dir)
    events_log = open(os.path.join(run_dir, "events.log")).read() if os.path.exists(
        os.path.join(run_dir, "events.log")) else ""
    summary = json.load(open(os.path.join(run_dir, "summary.json"))) if os.path.exists(
        os.path.join(run_dir, "summary.json")) else {}
    collisions = sum(1 for c in summary.get("closest_approach", [])
                     if c["distance"] < c["min_allowed"])
    result = {
        "robots": a.robots, "simulated_s": seconds, "seed": a.seed,
        "exit": out.returncode, "crashed": crashed, "passed": out.returncode == 0,
        "power_cycles": sum(1 for e in events if e["type"] == "power_off" and e["robot"] != "tpu"),
        "planner_restarts": 1,
        "loss_bursts": sum(1 for e in events if e["type"] == "network"),
        "network_lease_expiries": events_log.count("lease expired: not heard"),
        "client_failures": len(summary.get("client_failures", [])),
        "goals_reached": sum(len(r["goals_reached"]) for r in summary.get("robots", {}).values()),
        "goals_taken": goals, "goals_twice": twice, "collisions": collisions,
        "logs": len(glob.glob(os.path.join(run_dir, "*.trace"))), "unreadable_logs": unreadable,
        "wall_s": round(wall, 1), "load_before": round(load, 1),
        "load_after": round(os.getloadavg()[0], 1), "report": run_dir,
    }
    print(json.dumps(result))
    if not result["passed"]:
        print(out.stdout[-4000:] + out.stderr[-2000:], file=sys.stderr)
    ok = (not crashed and result["passed"] and not unreadable and twice == 0 and collisions == 0)
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
