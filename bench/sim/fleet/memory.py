#!/usr/bin/env python3
"""Memory per robot in a shared robot process: fleet_bench's patrol of N robots in one robot
process (`canopy sim --robots-per-process N`), and of one robot alone, each in a network
namespace of this script's own. The robot process's resident set (VmRSS, /proc/PID/status) is
read every second; "steady" is the median over the second half of the patrol, "peak" wait4's
ru_maxrss from the run report. Per robot is the slope: (RSS(N) - RSS(1)) / (N - 1).

    bench/sim/fleet/memory.py BUILD_DIR [--robots 13] [--seconds 30] [--runs 1] [--domain 203]

Results go to docs/performance.md ("A hundred robots on one machine") by hand. Needs root.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import fleet_bench  # noqa: E402

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
import netns  # noqa: E402  (bench/netns.py)


def rss_kb(pid):
    for line in open("/proc/%d/status" % pid):
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


def robot_processes(root):
    """The canopy-agent processes under `root` that run robots (not the planner `tpu`)."""
    out = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            cmd = open("/proc/%s/cmdline" % entry, "rb").read().split(b"\0")
            stat = open("/proc/%s/stat" % entry).read().rsplit(")", 1)[1].split()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if not cmd[0].endswith(b"canopy-agent") or b"tpu" in cmd:
            continue
        # The agent is a child of canopy sim (ip netns exec execs it).
        if int(stat[1]) == root:
            out.append(int(entry))
    return out


def one_run(a, n, ns, domain):
    folder = tempfile.mkdtemp(prefix="canopy-mem-%d-" % n)
    cols, rows, centres = fleet_bench.squares(n)
    fleet_bench.write_map(folder, cols, rows)
    fleet_bench.write_program(folder, n, centres)
    report = os.path.join(folder, "report")
    cmd = ["ip", "netns", "exec", ns, os.path.join(a.build, "cli", "canopy"), "sim",
           os.path.join(folder, "fleet.task"), "--speed", "1", "--duration", "%gs" % a.seconds,
           "--report", report, "--domain", str(domain), "--discovery", "multicast",
           "--robots-per-process", str(n)]
    samples = []
    sim = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT)
    started = None
    while sim.poll() is None:
        pids = robot_processes(sim.pid)
        if len(pids) == 1:
            try:
                samples.append((time.monotonic(), rss_kb(pids[0])))
            except (FileNotFoundError, ProcessLookupError):
                pass
            if started is None:
                started = time.monotonic()
        time.sleep(1)
    with open(os.path.join(report, "summary.json")) as f:
        s = json.load(f)
    startup = s.get("startup_s") or 0
    robots = [p for p in s["processes"] if p["host"] != "tpu"]
    goals = sum(len(r["goals_reached"]) for r in s["robots"].values())
    end = samples[-1][0] if samples else 0
    # The patrol runs from start-up until the end; its second half is the steady state.
    patrol = [kb for t, kb in samples if t >= end - a.seconds / 2]
    return {"robots": n, "steady_mb": statistics.median(patrol) / 1024 if patrol else 0,
            "peak_mb": robots[0]["max_rss_mb"], "goals": goals, "startup_s": startup}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("--robots", type=int, default=13)
    p.add_argument("--seconds", type=float, default=30)
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("--domain", type=int, default=203)
    a = p.parse_args()
    with netns.namespace("canopy_mem") as ns:
        for run in range(a.runs):
            load = os.getloadavg()[0]
            one = one_run(a, 1, ns, a.domain)
            many = one_run(a, a.robots, ns, a.domain)
            slope_steady = (many["steady_mb"] - one["steady_mb"]) / (a.robots - 1)
            slope_peak = (many["peak_mb"] - one["peak_mb"]) / (a.robots - 1)
            print(json.dumps({"run": run + 1, "one": one, "many": many,
                              "per_robot_steady_mb": round(slope_steady, 2),
                              "per_robot_peak_mb": round(slope_peak, 2), "load_before": load,
                              "load_after": os.getloadavg()[0]}), flush=True)


if __name__ == "__main__":
    main()
