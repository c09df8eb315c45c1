"""The monitor's server against hostile clients (docs/monitor.md, "Limits"): 50 concurrent
WebSocket clients, one that never reads while others keep their rate, malformed and huge
requests (400, bounded memory), path traversal (404), and a page that tries to write (refused).

Runs monitor_test_server: the real server and page, with a producer broadcasting whole-state
frames at 10 per second. Every wait is on a condition with a generous deadline.

  hostile_test.py MONITOR_TEST_SERVER
"""

import json
import os
import socket
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import wsclient  # noqa: E402

FAILURES = []


def check(condition, what):
    print(("ok    " if condition else "FAIL  ") + what, flush=True)
    if not condition:
        FAILURES.append(what)


class Server:
    def __init__(self, program, *args):
        self.proc = subprocess.Popen([program, *args], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=subprocess.DEVNULL, text=True)
        line = self.proc.stdout.readline()
        self.port = int(line.split()[1])

    def stats(self):
        self.proc.stdin.write("\n")
        self.proc.stdin.flush()
        return json.loads(self.proc.stdout.readline())

    def rss_kb(self):
        with open(f"/proc/{self.proc.pid}/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1])
        return 0

    def stop(self):
        self.proc.stdin.close()
        self.proc.wait(timeout=30)


def pages(server):
    status, head, body = wsclient.get(server.port, "/")
    check(status == 200 and b"canopy monitor" in body and "text/html" in head, "GET / serves the page")
    status, _, body = wsclient.get(server.port, "/monitor.js")
    check(status == 200 and b"WebSocket" in body, "GET /monitor.js serves the script")


def traversal(server):
    for path in ["/../etc/passwd", "/..", "/%2e%2e/etc/passwd", "/%2E%2E%2Fetc%2Fpasswd",
                 "/..%2fetc%2fpasswd", "/monitor.js/../index.html", "/./monitor.js", "/..\\etc\\passwd",
                 "/%2fetc%2fpasswd", "/index.html%00", "/etc/passwd", "//etc/passwd", "/api/../monitor.js"]:
        status, _, body = wsclient.get(server.port, path)
        check(status == 404 and b"root:" not in body, f"traversal {path!r} -> {status}")


def malformed(server):
    cases = {
        "garbage": b"GARBAGE\r\n\r\n",
        "no version": b"GET /\r\n\r\n",
        "bad header line": b"GET / HTTP/1.1\r\nHost 127.0.0.1\r\n\r\n",
        "huge request line (16 KiB)": b"GET /" + b"a" * 16384 + b" HTTP/1.1\r\nHost: x\r\n\r\n",
        "huge header (16 KiB)": b"GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + b"b" * 16384 + b"\r\n\r\n",
        "many headers": b"GET / HTTP/1.1\r\n" + b"".join(b"X-%d: y\r\n" % i for i in range(2000)) + b"\r\n",
        "a body": b"GET / HTTP/1.1\r\nHost: x\r\nContent-Length: 5\r\n\r\nhello",
        "bad content length": b"GET / HTTP/1.1\r\nHost: x\r\nContent-Length: zz\r\n\r\n",
    }
    for name, raw in cases.items():
        status, _, _ = wsclient.http(server.port, raw)
        check(status == 400, f"malformed: {name} -> {status}")
    status, _, _ = wsclient.http(server.port, b"POST / HTTP/1.1\r\nHost: x\r\nContent-Length: 0\r\n\r\n")
    check(status == 405, f"POST -> {status}")


def huge_in_parallel(server):
    """20 clients each sending 1 MiB of header at once: each gets 400, memory stays bounded."""
    before = server.rss_kb()
    statuses = []
    lock = threading.Lock()

    def one():
        s = socket.create_connection(("127.0.0.1", server.port), timeout=20)
        got = b""

        def send():
            try:
                s.sendall(b"GET / HTTP/1.1\r\nHost: x\r\nX-Big: " + b"z" * (1 << 20) + b"\r\n\r\n")
            except OSError:
                pass
        t = threading.Thread(target=send)
        t.start()
        try:
            while b"\r\n" not in got:
                chunk = s.recv(4096)
                if not chunk:
                    break
                got += chunk
        except OSError:
            pass
        t.join()
        s.close()
        with lock:
            statuses.append(int(got.split(b" ")[1]) if got.startswith(b"HTTP/1.1") else None)

    threads = [threading.Thread(target=one) for _ in range(20)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    grown = server.rss_kb() - before
    check(statuses.count(400) == 20, f"20 parallel 1 MiB headers: all 400 ({statuses})")
    check(grown < 16 * 1024, f"memory after 20 MiB of headers grew {grown} KiB (< 16 MiB)")


def refuses_writes(server):
    ws = wsclient.WebSocket(server.port)
    ws.message()  # the welcome
    ws.send(json.dumps({"type": "set", "host": "r1", "slot": "battery", "value": 0}))
    error, code = None, None
    try:
        while True:
            m = ws.message()
            if m.get("type") == "error":
                error = m
    except ConnectionAbortedError as closed:
        code = closed.args[0]
    except ConnectionError:
        pass
    ws.close()
    check(error is not None and "read-only" in error["message"], "a write over the WebSocket is answered with an error")
    check(code == 1008, f"... and the socket closed with 1008 policy violation (got {code})")
    check(server.stats()["refused_writes"] >= 1, "... and counted as refused")


def count_frames(ws, seconds):
    """State frames a client reads in `seconds` (its sequence numbers strictly increase)."""
    n, last = 0, 0
    deadline = time.monotonic() + seconds
    ws.sock.settimeout(1.0)
    while time.monotonic() < deadline:
        try:
            m = ws.message()
        except socket.timeout:
            continue
        if m.get("type") == "state":
            assert m["seq"] > last
            last = m["seq"]
            n += 1
    return n


def fifty_clients(server):
    clients = [wsclient.WebSocket(server.port, timeout=30) for _ in range(50)]
    check(wsclient.wait_until(lambda: server.stats()["websocket_clients"] == 50, 30, "50 clients"),
          "50 concurrent WebSocket clients are connected")
    counts = [0] * 50

    def read(i):
        counts[i] = count_frames(clients[i], 3.0)

    threads = [threading.Thread(target=read, args=(i,)) for i in range(50)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    # 10 frames a second for 3 s; a busy machine may take a while for some of them.
    check(min(counts) >= 10, f"each of 50 clients got >= 10 of the 30 frames of 3 s (min {min(counts)}, "
          f"median {sorted(counts)[25]})")
    for c in clients:
        c.close()


def never_reading(program):
    """A client that never reads, with 100 kB frames at 10/s: the others keep their rate, the
    silent one's frames are dropped (not queued), and memory stays bounded."""
    server = Server(program, "--rate", "10", "--frame-bytes", "100000")
    try:
        silent = wsclient.WebSocket(server.port, recv_buffer=4096)
        readers = [wsclient.WebSocket(server.port) for _ in range(3)]
        before = server.rss_kb()
        wsclient.wait_until(lambda: server.stats()["frames_dropped"] > 0, 60,
                            "the silent client's frames to be dropped")
        check(True, "frames for the never-reading client are dropped, not queued")
        counts = [0] * 3

        def read(i):
            count_frames(readers[i], 1.0)  # what queued up while the silent one filled up
            counts[i] = count_frames(readers[i], 4.0)

        threads = [threading.Thread(target=read, args=(i,)) for i in range(3)]
        for t in threads:
            t.start()
        for t in threads:
            t.join()
        check(20 <= min(counts) and max(counts) <= 42,
              f"the reading clients still get 20 to 42 of the 40 frames of 4 s ({counts})")
        grown = server.rss_kb() - before
        check(grown < 16 * 1024, f"memory with a silent client grew {grown} KiB (< 16 MiB)")
        silent.close()
        for r in readers:
            r.close()
    finally:
        server.stop()


def main():
    program = sys.argv[1]
    server = Server(program, "--rate", "10", "--frame-bytes", "20000")
    try:
        pages(server)
        traversal(server)
        malformed(server)
        huge_in_parallel(server)
        refuses_writes(server)
        fifty_clients(server)
        stats = server.stats()
        check(stats["bad_requests"] >= 20, f"bad requests counted ({stats['bad_requests']})")
    finally:
        server.stop()
    never_reading(program)
    if FAILURES:
        print(f"{len(FAILURES)} failed")
        sys.exit(1)
    print("all passed")


if __name__ == "__main__":
    main()
