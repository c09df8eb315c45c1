"""The monitor's page in headless Chromium (docs/monitor.md): during a simulated patrol
(`canopy sim examples/patrol/patrol.task --laps 1 --speed 5 --monitor ...`, real agents over
DDS) the page shows 3 robots and 4 hosts' trees whose node states change, nodes that finished
between two samples flash, and a robot's node panel shows a port's current value; then, over the
run's report, the slider at time t shows exactly the node states `canopy trace --at t` prints.
Last, live `for each` instances: tests/monitor/programs/shuttle.task's planner and two Workers
that join (`canopy agent` processes, `canopy monitor BUNDLE` on INSTANCES_DOMAIN): the page shows
each robot's instance under the ForEach node, moving. Screenshots (live, a port's value, the report
at 20 s, the instances) are written to ARTIFACTS.

  browser_test.py CANOPY SOURCE_DIR ARTIFACTS DOMAIN INSTANCES_DOMAIN
"""

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import browser  # noqa: E402
import wsclient  # noqa: E402

LETTER = {"IDLE": "I", "RUNNING": "R", "SUCCESS": "S", "FAILURE": "F", "SKIPPED": "K"}


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def trace_at(canopy, trace, t):
    """The host's node statuses at t, one letter per node in pre-order, from `canopy trace --at`."""
    out = subprocess.run([canopy, "trace", trace, "--at", str(t)], check=True, capture_output=True,
                         text=True).stdout
    letters = ""
    for line in out.splitlines()[1:]:
        if line.rstrip().endswith(":"):
            break  # a ForEach instance's section
        letters += LETTER[line.split()[-1]]
    return letters


def live(canopy, source, artifacts, domain, report):
    port = free_port()
    # Chromium first: it takes seconds to start on a busy machine, and the lap only about ten.
    page = browser.Browser("about:blank")
    sim = subprocess.Popen(
        [canopy, "sim", "examples/patrol/patrol.task", "--laps", "1", "--speed", "5", "--domain", domain,
         "--monitor", f"127.0.0.1:{port}", "--report", report],
        cwd=source, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        wsclient.wait_until(lambda: wsclient.get(port, "/api/mode")[0] == 200 if sim.poll() is None else True,
                            90, "the monitor to serve")
        assert sim.poll() is None, f"canopy sim ended before the monitor served: {sim.stdout.read()}"
        page.navigate(f"http://127.0.0.1:{port}/")
        shown = browser.wait_page(page, lambda s: s["ready"] and s["robots"] == 3 and s["hosts"] == 4, 60,
                                  "3 robots and 4 hosts' trees")
        print(f"ok    the live page shows {shown['robots']} robots and {shown['hosts']} hosts' trees")
        seen, counts, started, shot = set(), {}, [False], [False]

        def moving(s):
            assert not s["errors"], f"page errors: {s['errors']}"
            if s["visible_robots"] == 3 and len(s["trees"]) == 4:
                seen.add(tuple(sorted(s["trees"].items())))
                for host, n in s["transitions"].items():
                    counts.setdefault(host, set()).add(n)
            started[0] |= s["channels_with_command"] == 3
            if not shot[0] and started[0] and len(s["trees"]) == 4 and all(set(v) - {"I"} for v in s["trees"].values()):
                page.screenshot(os.path.join(artifacts, "monitor-live.png"))  # the fleet at work
                shot[0] = True
            # Every host's tree moved on at least three times, in at least two distinct shapes.
            return (len(seen) >= 2 and len(counts) == 4 and all(len(c) >= 3 for c in counts.values())
                    and started[0] and s["frames"] >= 10)
        last = browser.wait_page(page, moving, 120, "every host's node states to change, with robots and commands")
        print(f"ok    node states changed: {len(seen)} distinct tree states; transition counts "
              f"{ {h: sorted(c)[-1] for h, c in counts.items()} } after {last['frames']} frames; "
              f"3 robots on the map; each channel showed its START command; {last['events']} events; "
              f"at {last['t']} s simulated")
        port_value(page, artifacts, source)
        flashed = browser.wait_page(page, lambda s: s["flashes"] > 0, 60, "a node that finished between samples to flash")
        print(f"ok    {flashed['flashes']} flashes of nodes that finished between two samples")
    except BaseException:
        sim.send_signal(signal.SIGINT)  # the launcher stops its agents and the monitor
        sim.communicate(timeout=60)
        raise
    finally:
        if page:
            page.close()
    out, _ = sim.communicate(timeout=240)
    assert sim.returncode == 0, f"canopy sim failed:\n{out[-3000:]}"
    print("ok    canopy sim --monitor finished its lap")


# Clicks the robot r1's first node that reads the goal its planner sent (its port `goal` is bound
# to a slot) and reads the node panel's port rows.
PORT_PANEL = """(() => {
  const m = window.canopyMonitor;
  const host = m.fleet.hosts.find(h => h.name === 'r1');
  const i = host.nodes.findIndex(n => (n.ports || []).some(p => p.port === 'goal' && p.slot !== undefined));
  if (i < 0) return {error: 'no node of r1 has a port goal bound to a slot'};
  const slot = host.nodes[i].ports.find(p => p.port === 'goal').slot;
  document.querySelector('.host[data-host="r1"] li.node[data-node="' + i + '"] > .label').click();
  const row = k => document.querySelector('#node-info dd[data-row="' + k + '"]')?.textContent ?? null;
  return {slot, ports: [...document.querySelectorAll('#node-info dd[data-row="port"]')].map(d => d.textContent),
          value: m.state.trees.r1?.values?.[slot] ?? null, at: row('at'), line: row('line')};
})()"""


def port_value(page, artifacts, source):
    """Clicking a robot's node that reads `goal` shows `goal = (x, y, yaw) (SLOT)`: the value the
    robot's tree telemetry carries, in the tree format's syntax, then the slot's name; and where
    the node comes from, `patrol.task:LINE:COLUMN`, with that line of the program."""
    def shown():
        p = page.eval(PORT_PANEL)
        assert "error" not in p, p
        pattern = re.compile(r"^goal = \(-?[\d.]+, -?[\d.]+, -?[\d.]+\) \(" + re.escape(p["slot"]) + r"\)$")
        return p if p["value"] and any(pattern.match(t) for t in p["ports"]) else None
    p = wsclient.wait_until(shown, 60, "the node panel to show the goal port's current value")
    expected = f"goal = {p['value']} ({p['slot']})"
    assert expected in p["ports"], (expected, p)
    page.screenshot(os.path.join(artifacts, "monitor-port-value.png"))
    print(f"ok    r1's node panel shows the port's current value: {expected}")
    match = re.fullmatch(r"patrol\.task:(\d+):(\d+)", p["at"] or "")
    assert match, f"the node panel's `at` row: {p['at']!r}"
    with open(os.path.join(source, "examples/patrol/patrol.task"), encoding="utf-8") as f:
        line = f.read().split("\n")[int(match.group(1)) - 1]
    assert p["line"] == line.strip(), (p["line"], line)
    column = int(match.group(2))
    assert 1 <= column <= len(line) and not line[column - 1].isspace(), (column, line)
    print(f"ok    r1's node panel shows where the node comes from: {p['at']}  {p['line']}")


INSTANCES = """(() => {
  const m = window.canopyMonitor;
  if (!m || !m.fleet) return null;
  const out = {};
  for (const li of document.querySelectorAll('.host[data-host="tpu"] ul.instances li.instance')) {
    out[li.dataset.robot] = [...li.querySelectorAll('.label')].map(l => l.dataset.status).join('');
  }
  return {instances: out, flashes: m.flashes, errors: m.errors,
          foreach: [...document.querySelectorAll('.host[data-host="tpu"] ul.instances')].map(u => u.dataset.foreach)};
})()"""


def live_instances(canopy, source, artifacts, domain):
    """Two Workers join a running planner; the page shows each one's `for each` instance, per robot
    under the ForEach node, in more than one state, and their finished trips flash."""
    scratch = tempfile.mkdtemp(prefix="canopy-monitor-instances-")
    procs = []
    page = None
    try:
        bundle = os.path.join(scratch, "shuttle")
        subprocess.run([canopy, "compile", os.path.join(source, "tests/monitor/programs/shuttle.task"), "-o", bundle],
                       check=True)
        port = free_port()
        common = ["--domain", domain, "--partition", "monitor_browser_instances"]

        def start(args):
            procs.append(subprocess.Popen([canopy] + args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True))
        start(["monitor", bundle, "--port", str(port)] + common)
        start(["agent", bundle, "--host", "tpu", "--publish-tree", "--quiet"] + common)
        start(["agent", bundle, "--robot-type", "Worker", "--names", "w1,w2", "--publish-tree", "--quiet"] + common)
        wsclient.wait_until(lambda: wsclient.get(port, "/api/mode")[0] == 200, 60, "the instances' monitor to serve")
        page = browser.Browser(f"http://127.0.0.1:{port}/")
        shapes = {}

        def both(_):
            try:
                s = page.eval(INSTANCES)
            except RuntimeError:  # between two documents
                return None
            if s is None:
                return None
            assert not s["errors"], f"page errors: {s['errors']}"
            for robot, letters in s["instances"].items():
                shapes.setdefault(robot, set()).add(letters)
            ok = (sorted(s["instances"]) == ["w1", "w2"] and all(len(shapes[r]) >= 2 for r in ("w1", "w2"))
                  and s["flashes"] > 0)
            return s if ok else None
        s = wsclient.wait_until(lambda: both(None), 90, "w1's and w2's instances under tpu's ForEach, moving and flashing")
        page.screenshot(os.path.join(artifacts, "monitor-instances.png"))
        print(f"ok    live for-each instances per robot under ForEach node {s['foreach']}: "
              f"{ {r: sorted(v) for r, v in shapes.items()} }; {s['flashes']} flashes")
    finally:
        if page:
            page.close()
        for p in reversed(procs):
            p.send_signal(signal.SIGINT)
        for p in reversed(procs):
            try:
                p.communicate(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()
                p.communicate()
        shutil.rmtree(scratch, ignore_errors=True)


def report_mode(canopy, report, artifacts):
    monitor = subprocess.Popen([canopy, "monitor", "--report", report, "--port", "0"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    page = None
    try:
        line = monitor.stdout.readline()
        port = int(re.search(r"http://127\.0\.0\.1:(\d+)/", line).group(1))
        page = browser.Browser(f"http://127.0.0.1:{port}/?at=5")
        hosts = sorted(f[:-len(".trace")] for f in os.listdir(report) if f.endswith(".trace"))
        assert hosts == ["r1", "r2", "r3", "tpu"], hosts
        for t in (5, 12.5, 20, 33.3):
            page.navigate(f"http://127.0.0.1:{port}/?at={t}")
            shown = browser.wait_page(page, lambda s: s["ready"] and s["t"] == f"{t:.3f}" and len(s["trees"]) == 4,
                                      60, f"the report at {t} s")
            for host in hosts:
                expected = trace_at(canopy, os.path.join(report, host + ".trace"), t)
                got = shown["trees"][host]
                assert got == expected, f"{host} at {t} s: the page shows {got}, canopy trace --at {expected}"
            print(f"ok    at {t} s the slider shows the node states canopy trace --at prints, for {', '.join(hosts)}")
            if t == 33.3:  # by then the planner has sent each robot a goal, whatever its start-up took
                assert shown["channels_with_command"] == 3, f"at {t} s {shown['channels_with_command']} channels show START"
            if t == 20:
                page.screenshot(os.path.join(artifacts, "monitor-report-20s.png"))
    finally:
        if page:
            page.close()
        monitor.terminate()
        monitor.wait(timeout=20)


def main():
    canopy, source, artifacts, domain, instances_domain = sys.argv[1:6]
    if not browser.chromium_program():
        print("chromium is not installed (setup.sh installs it)")
        sys.exit(77)
    os.makedirs(artifacts, exist_ok=True)
    report = tempfile.mkdtemp(prefix="canopy-monitor-test-")
    try:
        live(canopy, source, artifacts, domain, report)
        report_mode(canopy, report, artifacts)
        live_instances(canopy, source, artifacts, instances_domain)
    finally:
        shutil.rmtree(report, ignore_errors=True)
    print(f"all passed; screenshots in {artifacts}")


if __name__ == "__main__":
    main()
