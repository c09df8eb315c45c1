#!/usr/bin/env python3
"""`canopy test` speed: N robots patrolling their own squares of an empty hall (the fleet of
bench/sim/fleet/fleet_bench.py), run in process on virtual time for a simulated duration.
Reports wall time, simulated/wall, peak memory and memory per robot (peak RSS of the run less
that of a 1-robot run, over N - 1), median of --runs runs. Results: docs/performance.md,
"canopy test".

    bench/sim/test/test_bench.py BUILD_DIR [--robots 3,30,100] [--seconds 600] [--runs 3]
"""
import argparse
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "fleet"))
import fleet_bench  # noqa: E402  (the fleet's program, world and map)


def write_test(folder, seconds):
    with open(os.path.join(folder, "fleet.test.yaml"), "w") as f:
        f.write("test: the fleet patrols\nprogram: fleet.task\nworld: world.yaml\n"
                "duration: %ds\nexpect:\n  - root: { host: tpu, status: RUNNING }\n" % seconds)


def run_once(build, folder):
    canopy = os.path.join(build, "cli", "canopy")
    report = tempfile.mkdtemp(prefix="canopy-test-bench-")
    began = time.monotonic()
    out = subprocess.run(["/usr/bin/time", "-v", canopy, "test", "--report", report,
                          os.path.join(folder, "fleet.test.yaml")],
                         capture_output=True, text=True)
    wall = time.monotonic() - began
    if out.returncode != 0:
        raise SystemExit("canopy test failed (%d):\n%s%s" % (out.returncode, out.stdout, out.stderr))
    rss_kb = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", out.stderr).group(1))
    [folder_name] = [d for d in os.listdir(report) if d != "bundles" and os.path.isdir(os.path.join(report, d))]
    summary = open(os.path.join(report, folder_name, "summary.txt")).read()
    goals = sum(len(line.split("goals:")[1].split()) for line in summary.splitlines()
                if "goals:" in line and "goals: none" not in line)
    return wall, rss_kb, goals


def measure(build, n, seconds, runs):
    folder = tempfile.mkdtemp(prefix="canopy-test-bench-%d-" % n)
    cols, rows, centres = fleet_bench.squares(n)
    fleet_bench.write_map(folder, cols, rows)
    fleet_bench.write_program(folder, n, centres)
    write_test(folder, seconds)
    results = [run_once(build, folder) for _ in range(runs)]
    wall = statistics.median(r[0] for r in results)
    rss = statistics.median(r[1] for r in results)
    return {"robots": n, "wall": wall, "speed": seconds / wall, "rss_mb": rss / 1024.0,
            "goals": results[0][2]}


def main():
    p = argparse.ArgumentParser()
    p.add_argument("build")
    p.add_argument("--robots", default="3,30,100")
    p.add_argument("--seconds", type=int, default=600)
    p.add_argument("--runs", type=int, default=3)
    a = p.parse_args()
    base = measure(a.build, 1, a.seconds, a.runs)
    print("load average before: %s" % open("/proc/loadavg").read().split()[:3])
    print("\n| robots | simulated | wall (median of %d) | × real time | peak RSS | per robot | goals reached |" % a.runs)
    print("|---|---|---|---|---|---|---|")
    for n in [int(x) for x in a.robots.split(",")]:
        r = measure(a.build, n, a.seconds, a.runs)
        per = (r["rss_mb"] - base["rss_mb"]) / max(1, n - 1)
        print("| %d | %d s | %.2f s | %.0f× | %.0f MB | %.2f MB | %d |" % (
            n, a.seconds, r["wall"], r["speed"], r["rss_mb"], per, r["goals"]))
        sys.stdout.flush()


if __name__ == "__main__":
    main()
