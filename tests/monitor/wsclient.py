"""A minimal HTTP and WebSocket client over raw sockets, for the monitor's tests and bench:
the tests need to do what a browser never does (never read, send huge or broken requests)."""

import base64
import json
import os
import socket
import struct
import time


def http(port, raw, timeout=10.0):
    """Sends raw request bytes; returns (status, headers text, body bytes)."""
    try:
        s = socket.create_connection(("127.0.0.1", port), timeout=timeout)
    except ConnectionRefusedError:
        return None, "", b""
    try:
        s.sendall(raw)
        data = b""
        while True:
            try:
                chunk = s.recv(65536)
            except (ConnectionResetError, socket.timeout):
                break
            if not chunk:
                break
            data += chunk
            if b"\r\n\r\n" in data:
                head, body = data.split(b"\r\n\r\n", 1)
                length = None
                for line in head.split(b"\r\n")[1:]:
                    k, _, v = line.partition(b":")
                    if k.strip().lower() == b"content-length":
                        length = int(v.strip())
                if length is not None and len(body) >= length:
                    break
    finally:
        s.close()
    if not data:
        return None, "", b""
    head, _, body = data.partition(b"\r\n\r\n")
    status = int(head.split(b" ", 2)[1])
    return status, head.decode("latin-1"), body


def get(port, path, extra=""):
    return http(port, f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n{extra}\r\n".encode())


class WebSocket:
    def __init__(self, port, path="/ws", timeout=10.0, recv_buffer=None):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        if recv_buffer:
            self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, recv_buffer)
        self.sock.settimeout(timeout)
        self.sock.connect(("127.0.0.1", port))
        key = base64.b64encode(os.urandom(16)).decode()
        self.sock.sendall(
            f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n".encode())
        self.buf = b""
        self.partial = b""
        self.partial_opcode = 0
        while b"\r\n\r\n" not in self.buf:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("closed during the handshake")
            self.buf += chunk
        head, self.buf = self.buf.split(b"\r\n\r\n", 1)
        self.status = int(head.split(b" ", 2)[1])
        if self.status != 101:
            raise ConnectionError(f"handshake answered {self.status}")

    def frame(self):
        """(opcode, payload) of the next frame."""
        while True:
            if len(self.buf) >= 2:
                n = self.buf[1] & 127
                off = 2
                if n == 126 and len(self.buf) >= 4:
                    n = int.from_bytes(self.buf[2:4], "big")
                    off = 4
                elif n == 127 and len(self.buf) >= 10:
                    n = int.from_bytes(self.buf[2:10], "big")
                    off = 10
                if n < 126 or off > 2:
                    if len(self.buf) >= off + n:
                        fin = self.buf[0] & 0x80
                        opcode = self.buf[0] & 15
                        payload = self.buf[off:off + n]
                        self.buf = self.buf[off + n:]
                        if opcode == 0:
                            self.partial += payload
                            if fin:
                                payload, self.partial = self.partial, b""
                                return self.partial_opcode, payload
                            continue
                        if not fin:
                            self.partial_opcode, self.partial = opcode, payload
                            continue
                        return opcode, payload
            chunk = self.sock.recv(262144)
            if not chunk:
                raise ConnectionError("closed")
            self.buf += chunk

    def message(self):
        """The next text message as JSON (pings answered, close raises)."""
        while True:
            opcode, payload = self.frame()
            if opcode == 1:
                return json.loads(payload)
            if opcode == 8:
                code = struct.unpack(">H", payload[:2])[0] if len(payload) >= 2 else None
                raise ConnectionAbortedError(code)
            if opcode == 9:
                self.send(payload, opcode=10)

    def send(self, payload, opcode=1):
        if isinstance(payload, str):
            payload = payload.encode()
        mask = os.urandom(4)
        n = len(payload)
        head = bytes([0x80 | opcode])
        if n < 126:
            head += bytes([0x80 | n])
        elif n < 65536:
            head += bytes([0x80 | 126]) + n.to_bytes(2, "big")
        else:
            head += bytes([0x80 | 127]) + n.to_bytes(8, "big")
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(head + mask + masked)

    def close(self):
        self.sock.close()


def wait_until(condition, timeout, what, poll=0.05):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(poll)
    raise AssertionError(f"timed out after {timeout} s waiting for {what}")
