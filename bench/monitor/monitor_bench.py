#!/usr/bin/env python3
"""What `canopy monitor` costs and how fresh its page is, on this machine.

fleet: `canopy sim --monitor` with N robot agents (real processes over DDS, bench/sim/fleet's
hall of small squares, speed 1). Once every host's tree is on the page it opens the page in
headless Chromium and CLIENTS - 1 raw WebSocket clients besides, and over --seconds measures the
page's updates per second (its own frame counter), each client's frames per second, and the
monitor process's CPU (utime + stime from /proc). Also every agent's tree telemetry (the line
each agent logs when it stops): payload bytes per second per robot.

patrol: `canopy sim examples/patrol/patrol.task --laps 1 --speed 1`: tree telemetry bytes per
second of each robot of the paper's patrol.

    bench/monitor/monitor_bench.py BUILD_DIR [--robots 30] [--clients 10] [--seconds 15]
        [--runs 3] [--domain 229] [--patrol]      (--runs 0 --patrol: the patrol only)

Medians of --runs runs. Results go to docs/performance.md ("Monitor") by hand.
"""
import argparse
import json
import os
import re
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(SOURCE, "tests", "monitor"))
sys.path.insert(0, os.path.join(SOURCE, "bench", "sim", "fleet"))
import browser  # noqa: E402
import fleet_bench  # noqa: E402
import wsclient  # noqa: E402

TELEMETRY = re.compile(r"canopy-agent\[(\w+)\]: tree telemetry: (\d+) samples, (\d+) payload bytes in ([\d.]+) s")


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def cpu_seconds(pid):
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def monitor_pid(port):
    """The `canopy monitor` child that serves `port` (read from /proc)."""
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            args = open(f"/proc/{pid}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        if b"monitor" in args and str(port).encode() in args:
            return int(pid)
    return None


def telemetry_rates(report):
    """Tree telemetry payload bytes per second and samples per second, per host."""
    rates = {}
    logs = os.path.join(report, "logs")
    for name in os.listdir(logs):
        if not name.endswith(".stderr"):
            continue
        for line in open(os.path.join(logs, name)):
            m = TELEMETRY.search(line)
            if m and float(m.group(4)) > 0:
                seconds = float(m.group(4))
                rates[m.group(1)] = (int(m.group(3)) / seconds, int(m.group(2)) / seconds)
    return rates


def stop(sim):
    sim.send_signal(signal.SIGINT)
    try:
        sim.communicate(timeout=120)
    except subprocess.TimeoutExpired:
        sim.kill()
        sim.communicate()


def fleet_run(canopy, n, clients, seconds, domain):
    folder = tempfile.mkdtemp(prefix=f"canopy-monitor-bench-{n}-")
    cols, rows, centres = fleet_bench.squares(n)
    fleet_bench.write_map(folder, cols, rows)
    fleet_bench.write_program(folder, n, centres)
    report = os.path.join(folder, "report")
    port = free_port()
    sim = subprocess.Popen([canopy, "sim", os.path.join(folder, "fleet.task"), "--speed", "1",
                            "--duration", "600s", "--domain", str(domain), "--report", report,
                            "--monitor", f"127.0.0.1:{port}"],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    page, sockets = None, []
    try:
        wsclient.wait_until(lambda: wsclient.get(port, "/api/mode")[0] == 200, 120, "the monitor")
        pid = monitor_pid(port)
        probe = wsclient.WebSocket(port, timeout=30)
        probe.message()

        def all_trees():
            m = probe.message()
            return m.get("type") == "state" and len(m["trees"]) == n + 1 and len(m["robots"]) == n
        wsclient.wait_until(all_trees, 300, f"all {n + 1} hosts' trees and {n} robots", poll=0)
        probe.close()
        page = browser.Browser("about:blank")
        page.navigate(f"http://127.0.0.1:{port}/")
        browser.wait_page(page, lambda s: s["ready"] and s["frames"] > 3, 60, "the page")
        counts = [0] * (clients - 1)
        stop_reading = threading.Event()

        def read(i, ws):
            ws.sock.settimeout(1.0)
            while not stop_reading.is_set():
                try:
                    if ws.message().get("type") == "state":
                        counts[i] += 1
                except socket.timeout:
                    continue
        sockets = [wsclient.WebSocket(port, timeout=30) for _ in range(clients - 1)]
        threads = [threading.Thread(target=read, args=(i, ws)) for i, ws in enumerate(sockets)]
        for t in threads:
            t.start()
        time.sleep(2)  # all clients settled
        start_counts = list(counts)
        start_frames = browser.page_state(page)["frames"]
        start_cpu, start = cpu_seconds(pid), time.monotonic()
        load = os.getloadavg()[0]
        time.sleep(seconds)
        wall = time.monotonic() - start
        cpu = cpu_seconds(pid) - start_cpu
        frames = browser.page_state(page)["frames"] - start_frames
        rates = [(c - s) / wall for c, s in zip(counts, start_counts)]
        stop_reading.set()
        for t in threads:
            t.join()
        result = {"robots": n, "clients": clients, "page_updates_per_s": round(frames / wall, 2),
                  "client_frames_per_s_min": round(min(rates), 2),
                  "client_frames_per_s_median": round(statistics.median(rates), 2),
                  "monitor_cpu_pct": round(100 * cpu / wall, 1), "load_1min": load}
    finally:
        for ws in sockets:
            ws.close()
        if page:
            page.close()
        stop(sim)
    rates = telemetry_rates(report)
    robots = [r for h, r in rates.items() if h != "tpu"]
    if robots:
        result["tree_bytes_per_s_per_robot"] = round(statistics.median(b for b, _ in robots), 1)
        result["tree_samples_per_s_per_robot"] = round(statistics.median(s for _, s in robots), 2)
    if "tpu" in rates:
        result["tree_bytes_per_s_planner"] = round(rates["tpu"][0], 1)
    return result


def patrol_run(canopy, domain):
    report = tempfile.mkdtemp(prefix="canopy-monitor-bench-patrol-")
    out = subprocess.run([canopy, "sim", "examples/patrol/patrol.task", "--laps", "1", "--speed", "1",
                          "--domain", str(domain), "--report", report], cwd=SOURCE,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    if out.returncode != 0:
        raise SystemExit(out.stdout[-3000:])
    return {h: {"bytes_per_s": round(b, 1), "samples_per_s": round(s, 2)}
            for h, (b, s) in sorted(telemetry_rates(report).items())}


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("--robots", type=int, default=30)
    p.add_argument("--clients", type=int, default=10)
    p.add_argument("--seconds", type=float, default=15)
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--domain", type=int, default=229)
    p.add_argument("--patrol", action="store_true", help="also measure the patrol's tree telemetry")
    a = p.parse_args()
    canopy = os.path.join(os.path.abspath(a.build), "cli", "canopy")
    if a.patrol:
        print(json.dumps({"patrol_tree_telemetry": patrol_run(canopy, a.domain)}), flush=True)
    runs = []
    for _ in range(a.runs):
        runs.append(fleet_run(canopy, a.robots, a.clients, a.seconds, a.domain))
        print(json.dumps(runs[-1]), flush=True)
    if not runs:  # --runs 0: the patrol's telemetry only
        return
    medians = {k: statistics.median(r[k] for r in runs) for k in runs[0] if isinstance(runs[0][k], (int, float))}
    print(json.dumps({"median_of": len(runs), **medians}))


if __name__ == "__main__":
    main()
