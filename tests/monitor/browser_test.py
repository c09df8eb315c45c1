"""The monitor's page in headless Chromium (docs/monitor.md): during a simulated patrol
(`canopy sim examples/patrol/patrol.task --laps 1 --speed 5 --monitor ...`, real agents over
DDS) the page shows 3 robots and 4 hosts' trees whose node states change; then, over the run's
report, the slider at time t shows exactly the node states `canopy trace --at t` prints.
Screenshots (live, and the report at 20 s) are written to ARTIFACTS.

  browser_test.py CANOPY SOURCE_DIR ARTIFACTS DOMAIN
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
    canopy, source, artifacts, domain = sys.argv[1:5]
    if not browser.chromium_program():
        print("chromium is not installed (setup.sh installs it)")
        sys.exit(77)
    os.makedirs(artifacts, exist_ok=True)
    report = tempfile.mkdtemp(prefix="canopy-monitor-test-")
    try:
        live(canopy, source, artifacts, domain, report)
        report_mode(canopy, report, artifacts)
    finally:
        shutil.rmtree(report, ignore_errors=True)
    print(f"all passed; screenshots in {artifacts}")


if __name__ == "__main__":
    main()
