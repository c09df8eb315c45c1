#!/usr/bin/env python3
"""What an idle robot agent costs in its own process: one robot agent and a planner that sends it
nothing (`sequence { Wait(1h); r1.Work(...) }`), alone in a network namespace of this script's
own, and the robot's CPU time over --seconds: user + system from /proc/PID/stat (clock ticks, as
measured before), and the sum of its threads' run time from /proc/PID/task/*/schedstat
(nanoseconds), and every thread's wake-ups (voluntary context switches, /proc/PID/task/*/status;
Fast DDS's threads have no names of their own and are listed as canopy-agent).

    bench/sim/fleet/idle_agent.py BUILD_DIR [--seconds 30] [--runs 3] [--sim] [--domain 201]
        [--lease 2s]

--sim adds the simulator plugin to the robot (a one-robot world, an empty hall), as `canopy sim`
runs it. Results go to docs/performance.md ("A hundred robots on one machine") by hand.
Needs root (ip netns).
"""
import argparse
import collections
import os
import statistics
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
import netns  # noqa: E402  (bench/netns.py)

PROGRAM = """fleet {
  planner tpu { tick = 100ms; }
  robot type Worker { tick = 50ms; }
  robot r1: Worker;
}

tree main() {
  sequence {
    Wait(1h);
    r1.Work(label = "r1", duration = 1s);
  }
}
"""

# With --sim: the robot's tree has the simulator's nodes, so its agent builds the simulated robot
# (its stepping thread and telemetry) at start, as in `canopy sim`.
SIM_PROGRAM = """import std.nav;

fleet {
  planner tpu { tick = 100ms; }
  robot type Turtle { tick = 50ms; }
  robot r1: Turtle;
}

tree Navigate(goal: Pose2D) on Turtle {
  var path: Path;
  ComputePathToPose(goal = goal, path -> path);
  FollowPath(path = path);
}

tree main() {
  sequence {
    Wait(1h);
    r1.Navigate(goal = Pose2D(2.0, 2.0, 0.0));
  }
}
"""

WORLD = "map: hall.yaml\nrobots:\n  r1: { start: [1.0, 1.0, 0.0] }\n"


def write_fleet(folder, sim):
    with open(os.path.join(folder, "idle.task"), "w") as f:
        f.write(SIM_PROGRAM if sim else PROGRAM)
    width = height = 40
    pixels = bytearray([254]) * (width * height)
    with open(os.path.join(folder, "hall.pgm"), "wb") as f:
        f.write(b"P5\n%d %d\n255\n" % (width, height))
        f.write(bytes(pixels))
    with open(os.path.join(folder, "hall.yaml"), "w") as f:
        f.write("image: hall.pgm\nresolution: 0.10\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    with open(os.path.join(folder, "world.yaml"), "w") as f:
        f.write(WORLD)


def work_plugin(build):
    return os.path.join(build, "tests", "agent", "libcanopy_agents_work_nodes.so")


def cpu_ticks(pid):
    fields = open("/proc/%d/stat" % pid).read().rsplit(")", 1)[1].split()
    return int(fields[11]) + int(fields[12])  # utime, stime (fields 14 and 15)


def thread_switches(pid):
    """Context switches by thread name (threads of one name added up)."""
    out = collections.Counter()
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            status = open("/proc/%d/task/%s/status" % (pid, tid)).read().splitlines()
        except FileNotFoundError:
            continue
        fields = dict(l.split(":", 1) for l in status if ":" in l)
        name = fields["Name"].strip()
        out[name] += int(fields["voluntary_ctxt_switches"])
    return out


def run_ns(pid):
    total = 0
    for tid in os.listdir("/proc/%d/task" % pid):
        try:
            total += int(open("/proc/%d/task/%s/schedstat" % (pid, tid)).read().split()[0])
        except FileNotFoundError:
            continue
    return total


def wait_for(proc, text, timeout=30):
    deadline = time.monotonic() + timeout
    for line in proc.stdout:
        if text in line:
            return
        if time.monotonic() > deadline:
            break
    raise SystemExit("no `%s` from an agent" % text)


def one_run(a, bundle, folder, ns):
    agent = os.path.join(a.build, "agent", "canopy-agent")
    common = ["--domain", str(a.domain), "--lease", a.lease, "--quiet"]
    work = work_plugin(a.build)
    robot_cmd = [agent, bundle, "--host", "r1", "--plugin", work] + common
    if a.sim:
        robot_cmd += ["--plugin", os.path.join(a.build, "sim", "nav", "libcanopy_nav_sim.so"),
                      "--set", "sim.world=" + os.path.join(folder, "world.yaml")]
    netns = ["ip", "netns", "exec", ns]
    robot = subprocess.Popen(netns + robot_cmd, stdout=subprocess.PIPE, text=True)
    planner = subprocess.Popen(netns + [agent, bundle, "--host", "tpu", "--plugin", work] +
                               common, stdout=subprocess.PIPE, text=True)
    try:
        wait_for(planner, "matched host=tpu")
        # `ip netns exec` execs the agent: the pid is the agent's.
        time.sleep(3)  # past the initial announcements and the first beats
        hz = os.sysconf("SC_CLK_TCK")
        t0, s0, c0, n0 = (time.monotonic(), thread_switches(robot.pid), cpu_ticks(robot.pid),
                          run_ns(robot.pid))
        time.sleep(a.seconds)
        t1, s1, c1, n1 = (time.monotonic(), thread_switches(robot.pid), cpu_ticks(robot.pid),
                          run_ns(robot.pid))
        wall = t1 - t0
        cpu_pct = 100.0 * (c1 - c0) / hz / wall
        run_pct = 100.0 * (n1 - n0) / 1e9 / wall
        wakeups = {n: (s1[n] - s0.get(n, 0)) / wall for n in s1}
        return cpu_pct, run_pct, wakeups
    finally:
        for p in (planner, robot):
            p.send_signal(2)
        for p in (planner, robot):
            try:
                p.wait(timeout=10)
            except subprocess.TimeoutExpired:
                p.kill()


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("--seconds", type=float, default=30)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--sim", action="store_true", help="the robot runs the simulator plugin")
    p.add_argument("--domain", type=int, default=201)
    p.add_argument("--lease", default="2s")
    a = p.parse_args()
    folder = tempfile.mkdtemp(prefix="canopy-idle-")
    write_fleet(folder, a.sim)
    bundle = os.path.join(folder, "bundle")
    canopy = os.path.join(a.build, "cli", "canopy")
    nodes = os.path.join(folder, "nodes.json")
    subprocess.run([canopy, "nodes", work_plugin(a.build), "-o", nodes], check=True)
    subprocess.run([canopy, "compile", os.path.join(folder, "idle.task"), "-o", bundle,
                    "--nodes", nodes], check=True)
    with netns.namespace("canopy_idle") as ns:
        cpus, runs = [], []
        for run in range(a.runs):
            load = os.getloadavg()[0]
            cpu, run_pct, wakeups = one_run(a, bundle, folder, ns)
            cpus.append(cpu)
            runs.append(run_pct)
            threads = ", ".join("%s %.1f" % (n, w) for n, w in
                                sorted(wakeups.items(), key=lambda kv: -kv[1]) if w >= 0.05)
            print("run %d: %.3f %% of a core (stat), %.3f %% (schedstat), %.1f wake-ups/s "
                  "(load %.1f): %s" % (run + 1, cpu, run_pct, sum(wakeups.values()), load,
                                       threads), flush=True)
        print("median %.3f %% of a core (stat), %.3f %% (schedstat) over %d runs of %g s%s" % (
            statistics.median(cpus), statistics.median(runs), a.runs, a.seconds,
            " (with the simulator)" if a.sim else ""))


if __name__ == "__main__":
    sys.exit(main())
