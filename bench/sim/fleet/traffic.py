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


def counters(ns):
    snmp = subprocess.run(["ip", "netns", "exec", ns, "cat", "/proc/net/snmp"],
                          stdout=subprocess.PIPE, text=True, check=True).stdout.splitlines()
    udp = [l.split() for l in snmp if l.startswith("Udp:")]
    fields = dict(zip(udp[0][1:], (int(x) for x in udp[1][1:])))
    dev = subprocess.run(["ip", "netns", "exec", ns, "cat", "/proc/net/dev"],
                         stdout=subprocess.PIPE, text=True, check=True).stdout
    lo = [l for l in dev.splitlines() if l.strip().startswith("lo:")][0].split(":")[1].split()
    return {"out": fields["OutDatagrams"], "in": fields["InDatagrams"],
            "drops": fields.get("RcvbufErrors", 0), "bytes": int(lo[8])}  # lo tx bytes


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
    ns = "canopy_traffic_%d" % os.getpid()
    subprocess.run(["ip", "netns", "add", ns], check=True)
    try:
        subprocess.run(["ip", "netns", "exec", ns, "ip", "link", "set", "lo", "up"], check=True)
        subprocess.run(["ip", "netns", "exec", ns, "ip", "route", "add", "224.0.0.0/4", "dev",
                        "lo"], check=True)
        report = tempfile.mkdtemp(prefix="canopy-traffic-")
        before = counters(ns)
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
        ready = counters(ns)
        ready_s = time.monotonic() - started
        time.sleep(2)
        steady0 = counters(ns)
        time.sleep(a.seconds)
        steady1 = counters(ns)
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
    finally:
        subprocess.run(["ip", "netns", "del", ns])


if __name__ == "__main__":
    main()
