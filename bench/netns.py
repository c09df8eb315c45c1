"""A network namespace of a bench's own (every bench that runs DDS traffic uses one): loopback up
and a multicast route, so that DDS discovery works inside it and meets nobody else's, and the
kernel's counters inside it hold the run's traffic and nothing else. Needs root and iproute2.

    with netns.namespace("canopy_loss") as ns:
        subprocess.run(["ip", "netns", "exec", ns, ...])
        netns.counters(ns)["out"]
"""
import contextlib
import os
import subprocess
import sys


@contextlib.contextmanager
def namespace(stem, skip_code=None):
    """Makes `stem`_PID, yields its name and deletes it afterwards. When it cannot be made: exit
    with `skip_code` after a SKIP line (a ctest's SKIP_RETURN_CODE), or stop with the reason."""
    ns = "%s_%d" % (stem, os.getpid())
    made = subprocess.run(["ip", "netns", "add", ns], capture_output=True, text=True)
    if made.returncode != 0:
        why = "cannot make a network namespace (needs root and iproute2): " + made.stderr.strip()
        if skip_code is not None:
            print("SKIP: " + why)
            sys.exit(skip_code)
        raise SystemExit(why)
    try:
        subprocess.run(["ip", "-n", ns, "link", "set", "lo", "up"], check=True)
        subprocess.run(["ip", "-n", ns, "route", "add", "224.0.0.0/4", "dev", "lo"], check=True)
        yield ns
    finally:
        subprocess.run(["ip", "netns", "del", ns])


def counters(ns):
    """Inside `ns`: UDP datagrams sent (`out`) and received (`in`), receive-buffer drops
    (`drops`, /proc/net/snmp), and the bytes and packets its loopback sent (`bytes`,
    `packets`, /proc/net/dev)."""
    snmp = subprocess.run(["ip", "netns", "exec", ns, "cat", "/proc/net/snmp"],
                          capture_output=True, text=True, check=True).stdout.splitlines()
    udp = [line.split() for line in snmp if line.startswith("Udp:")]
    fields = dict(zip(udp[0][1:], (int(x) for x in udp[1][1:])))
    dev = subprocess.run(["ip", "netns", "exec", ns, "cat", "/proc/net/dev"],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    lo = [line.split(":", 1)[1].split() for line in dev if line.strip().startswith("lo:")][0]
    return {"out": fields["OutDatagrams"], "in": fields["InDatagrams"],
            "drops": fields.get("RcvbufErrors", 0), "bytes": int(lo[8]), "packets": int(lo[9])}
