#!/usr/bin/env python3
"""The patrol (examples/patrol) over a lossy network: `canopy sim` with every agent on Fast DDS's
test UDPv4 transport dropping a share of what it sends (`canopy-agent --network-profile
loss=N%`, docs/protocol.md "Lossy networks"), in a network namespace of its own so that the
namespace's counters hold the fleet's traffic and nothing else.

    bench/faults/loss_patrol.py BUILD_DIR [--loss 0,10,30] [--runs 3] [--laps 2] [--speed 4]
        [--lease 2s]

`canopy sim` has no option for a network profile yet, so each run puts a copy of `canopy` in a
scratch folder beside a `canopy-agent` wrapper that adds the profile to every agent's command line
(canopy sim runs the `canopy-agent` beside it). Needs root (ip netns).

Per run, from the run report and the transition logs:
- laps: the fewest laps of a robot (the run stops when every robot has --laps);
- goal latency: wall time from the planner sending a START to its first reply from the robot (the
  robot's first state as the planner sees it), median, p90 and max over every goal but each
  robot's first, which waits for discovery (its worst is reported as the join);
- datagrams and RTPS bytes per action: the namespace's UDP datagrams sent (/proc/net/snmp) and
  the bytes sent on its loopback less 28 bytes of IPv4 + UDP header each (/proc/net/dev), over
  the goals the planner sent; this is all the fleet's DDS traffic (discovery, presence, the
  simulator's telemetry, the channels), divided by its actions;
- lease expiries: the planner's `robot rX left` (presence) and ServerLost replies: every one is
  false, nothing is powered off;
- goals lost (a START the planner sent that no robot took in and whose end the planner never
  heard; the goal in flight at the stop aside; a goal failed by a lease expiry before it was
  delivered is counted apart) and goals executed twice (a goal id a robot took in twice).

Prints one JSON line per run and a table of medians; results go in docs/performance.md ("Faults:
lossy Wi-Fi") by hand, with the load.
"""
import argparse
import glob
import json
import os
import shutil
import statistics
import struct
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
import netns  # noqa: E402  (bench/netns.py)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PATROL = os.path.join(ROOT, "examples", "patrol", "patrol.task")

SENT_COMMAND, RECEIVED_COMMAND, SENT_REPLY, RECEIVED_REPLY = range(4)
START = 0
SERVER_LOST = 7
TERMINAL = {1, 3, 4, 5, 6, 7}  # ReplyKind: Rejected, Succeeded, Failed, Canceled, Skipped, ServerLost


def read_trace(path):
    """(host, channels, messages) of a transition log (engine/transition_log.h, version 3):
    messages as (time_ns, event, kind, channel name, goal id)."""
    data = open(path, "rb").read()
    if data[:8] != b"CNPYTRC1":
        raise SystemExit("%s: not a transition log" % path)
    pos = 8
    _version, name_len = struct.unpack_from("<II", data, pos)
    pos += 8
    host = data[pos:pos + name_len].decode()
    pos += name_len
    (count,) = struct.unpack_from("<I", data, pos)
    pos += 4
    for _ in range(count):
        (n,) = struct.unpack_from("<I", data, pos)
        pos += 4 + n
    channels, messages = {}, []
    while pos + 16 <= len(data):
        t, node = struct.unpack_from("<qI", data, pos)
        if node in (0xFFFFFFFF, 0xFFFFFFFD):
            length, ident = struct.unpack_from("<HH", data, pos + 12)
            payload = data[pos + 16:pos + 16 + length]
            if node == 0xFFFFFFFD:
                channels[ident] = payload.decode()
            pos += 16 + (length + 15) // 16 * 16
        elif node == 0xFFFFFFFE:
            if pos + 32 > len(data):
                break
            event, kind, channel = struct.unpack_from("<BBH", data, pos + 12)
            (goal,) = struct.unpack_from("<Q", data, pos + 16)
            messages.append((t, event, kind, channels.get(channel, "?"), goal))
            pos += 32
        else:
            pos += 16
    return host, messages


def scratch_canopy(build, loss):
    """A folder with canopy, the nav plugin and a canopy-agent that adds the network profile."""
    folder = tempfile.mkdtemp(prefix="canopy-loss-bin-")
    shutil.copy2(os.path.join(build, "cli", "canopy"), os.path.join(folder, "canopy"))
    os.symlink(os.path.join(build, "sim", "nav", "libcanopy_nav_sim.so"),
               os.path.join(folder, "libcanopy_nav_sim.so"))
    agent = os.path.join(build, "agent", "canopy-agent")
    profile = " --network-profile loss=%d%%" % loss if loss else ""
    with open(os.path.join(folder, "canopy-agent"), "w") as f:
        f.write("#!/bin/sh\nexec %s \"$@\"%s\n" % (agent, profile))
    os.chmod(os.path.join(folder, "canopy-agent"), 0o755)
    return folder


def percentile(values, q):
    if not values:
        return float("nan")
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def analyse(report, speed):
    planner_sent, first_reply, lost_replies, ended = {}, {}, 0, set()
    received = {}
    for path in glob.glob(os.path.join(report, "*.trace")):
        host, messages = read_trace(path)
        for t, event, kind, channel, goal in messages:
            if host == "tpu":
                if event == SENT_COMMAND and kind == START:
                    planner_sent[(channel, goal)] = t
                elif event == RECEIVED_REPLY:
                    if kind in TERMINAL:
                        ended.add((channel, goal))
                    if kind == SERVER_LOST:
                        lost_replies += 1
                    else:
                        first_reply.setdefault((channel, goal), t)
            elif event == RECEIVED_COMMAND and kind == START:
                received.setdefault(channel, []).append(goal & 0xFFFFFFFF)
    # A robot's first goal waits for discovery to match the planner and the robot, which on a
    # lossy link takes longer than any goal after it (Fast DDS's built-in discovery writers keep
    # their own 3 s heartbeat): reported apart, as the join.
    firsts = {}
    for (channel, goal), t in planner_sent.items():
        if channel not in firsts or goal < firsts[channel][0]:
            firsts[channel] = (goal, t)
    join = [(first_reply[(c, g)] - t) / 1e6 / speed for c, (g, t) in firsts.items()
            if (c, g) in first_reply]
    latencies = [(first_reply[g] - t) / 1e6 / speed for g, t in planner_sent.items()
                 if g in first_reply and firsts[g[0]][0] != g[1]]
    twice = sum(len(ids) - len(set(ids)) for ids in received.values())
    # Lost: a goal its robot never took in and the planner never heard the end of. A goal whose
    # client failed (the server lost) before it was delivered is superseded by the planner's
    # next one (KEEP_LAST 1): the planner knows, so it is counted apart. The last goal of each
    # channel may be in flight at the stop.
    lost = superseded = 0
    for channel in {c for c, _ in planner_sent}:
        sent = sorted(g for c, g in planner_sent if c == channel)
        taken = set(received.get(channel, []))
        for g in sent[:-1]:
            if g not in taken:
                if (channel, g) in ended:
                    superseded += 1
                else:
                    lost += 1
    left = 0
    for path in glob.glob(os.path.join(report, "logs", "tpu*.stderr")):
        left += sum(1 for line in open(path) if " left" in line and "robot r" in line)
    return {"goals": len(planner_sent), "join_ms_max": max(join) if join else float("nan"),
            "latency_ms_median": statistics.median(latencies),
            "latency_ms_p90": percentile(latencies, 0.9), "latency_ms_max": max(latencies),
            "server_lost": lost_replies, "presence_left": left, "goals_lost": lost,
            "failed_before_delivery": superseded,
            "goals_twice": twice}


def run(build, loss, laps, speed, lease, domain):
    report = tempfile.mkdtemp(prefix="canopy-loss-%d-" % loss)
    # 77: ctest's SKIP_RETURN_CODE, where no namespace can be made.
    with netns.namespace("canopy_loss", skip_code=77) as ns:
        folder = scratch_canopy(build, loss)
        try:
            before = netns.counters(ns)
            load = os.getloadavg()[0]
            began = time.monotonic()
            out = subprocess.run(
                ["ip", "netns", "exec", ns, os.path.join(folder, "canopy"), "sim", PATROL,
                 "--laps", str(laps), "--speed", str(speed), "--lease", lease, "--domain",
                 str(domain), "--duration", "%ds" % (150 * laps), "--report", report],
                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            wall = time.monotonic() - began
            after = netns.counters(ns)
        finally:
            shutil.rmtree(folder)
    if out.returncode != 0:
        print(out.stdout[-3000:], file=sys.stderr)
        raise SystemExit("canopy sim failed (%d) at %d%% loss; report %s" % (out.returncode, loss,
                                                                           report))
    with open(os.path.join(report, "summary.json")) as f:
        s = json.load(f)
    r = analyse(report, speed)
    datagrams = after["out"] - before["out"]
    rtps_bytes = (after["bytes"] - before["bytes"]) - 28 * (after["packets"] - before["packets"])
    collisions = sum(1 for c in s["closest_approach"] if c["distance"] < c["min_allowed"])
    r.update({"loss": loss, "laps": min(x["laps"] for x in s["robots"].values()),
              "stop": s["stop_reason"], "sim_s": s["sim_time_s"], "wall_s": round(wall, 1),
              "datagrams_per_action": round(datagrams / max(1, r["goals"])),
              "bytes_per_action": round(rtps_bytes / max(1, r["goals"])),
              "client_failures": len(s["client_failures"]), "collisions": collisions,
              "load_before": round(load, 1), "load_after": round(os.getloadavg()[0], 1),
              "report": report})
    return r


def table_rows(table):
    return [r for rows in table for r in rows]


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    p.add_argument("build")
    p.add_argument("--loss", default="0,10,30")
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--laps", type=int, default=2)
    p.add_argument("--speed", type=float, default=4)
    p.add_argument("--lease", default="2s")
    p.add_argument("--domain", type=int, default=192)
    p.add_argument("--check", action="store_true",
                   help="exit 1 unless every run completed its laps with no goal lost or run "
                        "twice and no collision (the ctest LossyPatrol.*)")
    a = p.parse_args()
    a.build = os.path.abspath(a.build)
    table = []
    for loss in [int(x) for x in a.loss.split(",")]:
        rows = []
        for _ in range(a.runs):
            r = run(a.build, loss, a.laps, a.speed, a.lease, a.domain)
            print(json.dumps(r), flush=True)
            rows.append(r)
        table.append(rows)
    print("\n| loss | laps (min) | goals | goal latency median / p90 / max | join (worst) | "
          "datagrams / action | RTPS bytes / action | lease expiries (presence, ServerLost) | "
          "goals lost / twice | collisions | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for rows in table:
        med = lambda k: statistics.median(r[k] for r in rows)  # noqa: E731
        print("| %d %% | %s | %s | %.1f / %.1f / %.0f ms | %.1f s | %d | %d | %s, %s | %s / %s | "
              "%s | %.1f-%.1f |" % (
                  rows[0]["loss"], "/".join(str(r["laps"]) for r in rows),
                  "/".join(str(r["goals"]) for r in rows), med("latency_ms_median"),
                  med("latency_ms_p90"), med("latency_ms_max"),
                  max(r["join_ms_max"] for r in rows) / 1000.0, med("datagrams_per_action"),
                  med("bytes_per_action"), "/".join(str(r["presence_left"]) for r in rows),
                  "/".join(str(r["server_lost"]) for r in rows),
                  sum(r["goals_lost"] for r in rows), sum(r["goals_twice"] for r in rows),
                  sum(r["collisions"] for r in rows), min(r["load_before"] for r in rows),
                  max(r["load_after"] for r in rows)))
    if a.check:
        bad = [r for rows in table for r in rows
               if r["laps"] < a.laps or r["goals_lost"] or r["goals_twice"] or r["collisions"]]
        for r in table_rows(table):
            if r not in bad:
                shutil.rmtree(r["report"], ignore_errors=True)
        for r in bad:
            print("FAIL at %d%% loss: %d laps of %d, %d goals lost, %d run twice, %d collisions; "
                  "report %s" % (r["loss"], r["laps"], a.laps, r["goals_lost"], r["goals_twice"],
                                 r["collisions"], r["report"]))
        sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
