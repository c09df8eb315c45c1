#!/usr/bin/env python3
"""What a simulated fleet sends over RTPS, per robot, counted by the kernel: `canopy sim` runs
alone in a network namespace of this script's own (so /proc/net/snmp's UDP counters and the
namespace's loopback byte counters are the fleet's and nobody else's), and the counters are read
at launch, when every agent is ready (discovery), and over a steady stretch after that.

    bench/sim/fleet/traffic.py BUILD_DIR FLEET_DIR [--seconds 20] [--speed 1] [--idle]

FLEET_DIR is a folder fleet_bench.py wrote (fleet.task, world.yaml, hall.*). Every datagram is
counted: the action channels, presence, discovery and the simulator's telemetry (which a real
robot would not send over canopy's domain); --idle compiles a planner that sends no goal, so
only presence, liveliness and telemetry remain.
Needs root (ip netns).
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
import netns  # noqa: E402  (bench/netns.py)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("fleet")
    p.add_argument("--seconds", type=float, default=20)
    p.add_argument("--speed", type=float, default=1)
    p.add_argument("--idle", action="store_true")
    a = p.parse_args()
    program = os.path.join(a.fleet, "fleet.task")
    robots = len(re.findall(r"\br\d+ *:", open(os.path.join(a.fleet, "world.yaml")).read()))
    if a.idle:
        text = open(program).read()
        body = text[text.index("tree main() {"):]
        text = text.replace(body, "tree main() {\n  sequence {\n    Wait(1h);\n" +
                            body[len("tree main() {\n"):].rstrip().rstrip("}") + "  }\n}\n")
        program = os.path.join(a.fleet, "idle.task")
        open(program, "w").write(text)
    with netns.namespace("canopy_traffic") as ns:
        report = tempfile.mkdtemp(prefix="canopy-traffic-")
        before = netns.counters(ns)
        out_path = os.path.join(report, "sim.out")
        out = open(out_path, "w")
        sim = subprocess.Popen(["ip", "netns", "exec", ns, os.path.join(a.build, "cli", "canopy"),
                                "sim", program, "--speed", str(a.speed), "--duration", "1h",
                                "--report", report, "--domain", "7"],
                               stdout=out, stderr=subprocess.STDOUT)
        started = time.monotonic()
        # The progress view starts once every agent is ready (a file, not a pipe: nobody would
        # read a pipe afterwards, and a full one would stop canopy sim).
        while sim.poll() is None and not any(l.startswith("[") for l in open(out_path)):
            time.sleep(0.1)
        ready = netns.counters(ns)
        ready_s = time.monotonic() - started
        time.sleep(2)
        steady0 = netns.counters(ns)
        time.sleep(a.seconds)
        steady1 = netns.counters(ns)
        sim.send_signal(2)
        sim.wait()
        per = lambda k, x, y, s: (y[k] - x[k]) / robots / s
        print("robots %d, speed %g%s: ready after %.1f s" % (robots, a.speed,
                                                            " (idle)" if a.idle else "", ready_s))
        print("  start-up (discovery and first samples): %d datagrams, %.1f MB in all; %.0f "
              "datagrams, %.1f kB per robot" % (
                  ready["out"] - before["out"], (ready["bytes"] - before["bytes"]) / 1e6,
                  (ready["out"] - before["out"]) / robots,
                  (ready["bytes"] - before["bytes"]) / robots / 1e3))
        print("  steady: %.0f datagrams/s and %.1f kB/s per robot sent; %d receive-buffer drops"
              % (per("out", steady0, steady1, a.seconds),
                 per("bytes", steady0, steady1, a.seconds) / 1e3,
                 steady1["drops"] - steady0["drops"]))


if __name__ == "__main__":
    main()
