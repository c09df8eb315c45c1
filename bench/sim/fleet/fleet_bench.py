#!/usr/bin/env python3
"""The simulated fleet's cost on this machine: `canopy sim` with 3, 30 and 100 robot agents (one
process each) patrolling their own small squares in an empty hall, at several speeds.

For each run it reports the real-time factor the fleet kept up with, the telemetry lag (how far
behind the shared simulated clock the robots' samples arrived: an agent that cannot keep up with
--speed falls behind), and each robot agent's CPU time and peak memory (wait4's rusage, from the
run report's summary.json).

    bench/sim/fleet/fleet_bench.py BUILD_DIR [--robots 3,30,100] [--speeds 1,5,10] [--seconds 20]
        [--discovery auto|multicast|server]

`canopy sim` uses a discovery server from 10 robots on (--discovery auto), starts the agents 8 at
a time, and robots hear only the robots in the telemetry cells around them (docs/simulator.md).

Results go to docs/performance.md ("Simulated fleet") by hand.
"""
import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time

SPACING = 3.0  # metres between the robots' squares
SIDE = 1.5     # the side of each robot's square


def write_map(folder, cols, rows):
    """An empty hall with a wall around it, 0.1 m per cell (ROS map_server format)."""
    res = 0.1
    width = int(round((cols * SPACING + 1.0) / res))
    height = int(round((rows * SPACING + 1.0) / res))
    pixels = bytearray([254]) * (width * height)
    for x in range(width):
        pixels[x] = pixels[(height - 1) * width + x] = 0
    for y in range(height):
        pixels[y * width] = pixels[y * width + width - 1] = 0
    with open(os.path.join(folder, "hall.pgm"), "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (width, height))
        f.write(bytes(pixels))
    with open(os.path.join(folder, "hall.yaml"), "w") as f:
        f.write("image: hall.pgm\nresolution: %.2f\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n" % res)


def squares(n):
    cols = math.ceil(math.sqrt(n))
    rows = math.ceil(n / cols)
    centres = []
    for i in range(n):
        cx = 0.5 + SPACING * (i % cols) + SPACING / 2
        cy = 0.5 + SPACING * (i // cols) + SPACING / 2
        centres.append((cx, cy))
    return cols, rows, centres


def corners(cx, cy):
    h = SIDE / 2
    return [(cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h)]


def write_program(folder, n, centres, robot_tick="50ms"):
    names = ["r%d" % (i + 1) for i in range(n)]
    lines = ["import std.nav;", "", "fleet {", "  planner tpu { tick = 100ms; }",
             "  robot type Turtle { tick = %s; recovery = Recover; }" % robot_tick,
             "  robot %s: Turtle;" % ", ".join(names), "}", "",
             "tree Navigate(goal: Pose2D) on Turtle {", "  var path: Path;",
             "  ComputePathToPose(goal = goal, path -> path);", "  FollowPath(path = path);", "}",
             "", "tree Recover() on Turtle { Wait(1s); }", "",
             "tree Patrol(r: Turtle, goals: Pose2D[]) {", "  var next: int = 0;", "  repeat {",
             "    force success {", "      r.Navigate(goal = goals[next]);",
             "      next = (next + 1) % len(goals);", "    }", "  }", "}", "", "tree main() {",
             "  parallel all {"]
    for name, (cx, cy) in zip(names, centres):
        poses = ", ".join("Pose2D(%.2f, %.2f, 0.0)" % c for c in corners(cx, cy))
        lines.append("    Patrol(r = %s, goals = [%s]);" % (name, poses))
    lines += ["  }", "}", ""]
    with open(os.path.join(folder, "fleet.task"), "w") as f:
        f.write("\n".join(lines))
    with open(os.path.join(folder, "world.yaml"), "w") as f:
        f.write("map: hall.yaml\nrobots:\n")
        for name, (cx, cy) in zip(names, centres):
            x, y = corners(cx, cy)[0]
            f.write("  %s: { start: [%.2f, %.2f, 0.0] }\n" % (name, x, y))


def run(build, n, speed, seconds, domain, discovery, robot_tick, per_process):
    folder = tempfile.mkdtemp(prefix="canopy-fleet-%d-" % n)
    cols, rows, centres = squares(n)
    write_map(folder, cols, rows)
    write_program(folder, n, centres, robot_tick)
    report = os.path.join(folder, "report")
    canopy = os.path.join(build, "cli", "canopy")
    # Simulated time starts when the whole fleet is ready (docs/simulator.md), so the duration
    # is the patrol's alone; the start-up is reported on its own.
    cmd = [canopy, "sim", os.path.join(folder, "fleet.task"), "--speed", str(speed),
           "--duration", "%gs" % (seconds * speed), "--report", report,
           "--domain", str(domain), "--discovery", discovery,
           "--robots-per-process", str(per_process)]
    load_before = os.getloadavg()[0]
    started = time.monotonic()
    out = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.monotonic() - started
    if out.returncode != 0:
        print(out.stdout[-3000:], file=sys.stderr)
        raise SystemExit("canopy sim failed with %d (%d robots, speed %g)" % (out.returncode, n,
                                                                               speed))
    with open(os.path.join(report, "summary.json")) as f:
        s = json.load(f)
    robots = s["robots"].values()
    lag_mean = sum(r["telemetry"]["lag_mean_s"] for r in robots) / n
    lag_max = max(r["telemetry"]["lag_max_s"] for r in robots)
    samples = sum(r["telemetry"]["samples"] for r in robots)
    goals = sum(len(r["goals_reached"]) for r in robots)
    agents = [p for p in s["processes"] if p["host"] != "tpu"]
    killed = sum(1 for p in s["processes"] if p.get("killed_at_stop"))
    planner = [p for p in s["processes"] if p["host"] == "tpu"][0]
    cpu = sum(p["cpu_s"] for p in agents) / n
    rss = sum(p["max_rss_mb"] for p in agents) / n
    return {
        "robots": n, "speed": speed, "sim_s": s["sim_time_s"], "run_wall_s": s["wall_time_s"],
        "total_wall_s": round(wall, 1), "lag_mean_s": round(lag_mean, 3), "lag_max_s": lag_max,
        "samples_per_robot": samples // n, "goals": goals,
        "agent_cpu_s": round(cpu, 2), "agent_cpu_pct": round(100 * cpu / s["wall_time_s"], 1),
        "telemetry_hz_per_robot": round(samples / n / s["wall_time_s"], 1),
        "agent_rss_mb": round(rss, 1), "planner_cpu_s": planner["cpu_s"],
        "planner_rss_mb": planner["max_rss_mb"], "startup_s": s.get("startup_s"),
        "discovery": s.get("discovery"), "killed_at_stop": killed,
        "load_before": load_before, "load_after": os.getloadavg()[0],
    }


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("--robots", default="3,30,100")
    p.add_argument("--speeds", default="1,5")
    p.add_argument("--seconds", type=float, default=20.0, help="wall seconds of simulation per run")
    p.add_argument("--domain", type=int, default=199)
    p.add_argument("--discovery", default="auto", choices=["auto", "multicast", "server"])
    p.add_argument("--robot-tick", default="50ms", help="the robots' tick period in the program")
    p.add_argument("--robots-per-process", type=int, default=0,
                   help="canopy sim --robots-per-process (0: its default, by fleet size)")
    a = p.parse_args()
    rows = []
    for n in [int(x) for x in a.robots.split(",")]:
        for speed in [float(x) for x in a.speeds.split(",")]:
            r = run(a.build, n, speed, a.seconds, a.domain, a.discovery, a.robot_tick,
                    a.robots_per_process)
            print(json.dumps(r), flush=True)
            rows.append(r)
    print("\n| robots | speed | start-up | telemetry lag mean / max (sim s) | goals reached | "
          "agent CPU | agent peak RSS | planner CPU | killed at stop | load |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %d | %g | %.1f s | %.3f / %.3f | %d in %.0f s | %.1f %% | %.1f MB | %.2f s | %d | "
              "%.0f-%.0f |" % (
                  r["robots"], r["speed"], r["startup_s"] or 0, r["lag_mean_s"], r["lag_max_s"],
                  r["goals"], r["run_wall_s"], r["agent_cpu_pct"], r["agent_rss_mb"],
                  r["planner_cpu_s"], r["killed_at_stop"], r["load_before"], r["load_after"]))


if __name__ == "__main__":
    main()
