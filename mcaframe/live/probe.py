"""A minimal Foxglove WebSocket client, stdlib only: subscribes to every channel and counts.

What `mcaframe bench live` connects as "a client" (in its own process, as Foxglove would be):
it completes the WebSocket handshake with the `foxglove.sdk.v1` subprotocol, subscribes to each
channel the server advertises (also ones advertised later) and reads and discards every
message. It prints `ready` once subscribed and, at the end of its input, the message count.

    python -m mcaframe.live.probe ws://127.0.0.1:8765
"""

from __future__ import annotations

import base64
import json
import os
import socket
import struct
import sys
import threading
from urllib.parse import urlparse


class Probe:
    def __init__(self, url: str):
        parsed = urlparse(url)
        self.sock = socket.create_connection((parsed.hostname, parsed.port or 80), timeout=10)
        key = base64.b64encode(os.urandom(16)).decode()
        request = (f"GET / HTTP/1.1\r\nHost: {parsed.hostname}:{parsed.port}\r\n"
                   "Upgrade: websocket\r\nConnection: Upgrade\r\n"
                   f"Sec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n"
                   "Sec-WebSocket-Protocol: foxglove.sdk.v1\r\n\r\n")
        self.sock.sendall(request.encode())
        head = b""
        while b"\r\n\r\n" not in head:
            chunk = self.sock.recv(4096)
            if not chunk:
                raise ConnectionError("the server closed the connection during the handshake")
            head += chunk
        status, _, rest = head.partition(b"\r\n\r\n")
        if b" 101 " not in status.split(b"\r\n")[0]:
            raise ConnectionError(f"handshake refused: {status.decode(errors='replace')}")
        self.sock.settimeout(None)
        self.buffer = bytearray(rest)
        self.offset = 0
        self.messages = 0
        self.subscriptions = 0
        self.ready = threading.Event()

    def _read(self, n: int) -> bytes:
        """n bytes off the socket; one buffer read from an offset, compacted now and then."""
        buffer = self.buffer
        while len(buffer) - self.offset < n:
            chunk = self.sock.recv(1 << 18)
            if not chunk:
                raise ConnectionError("closed")
            if self.offset > 1 << 20:
                del buffer[:self.offset]
                self.offset = 0
            buffer += chunk
        out = bytes(buffer[self.offset:self.offset + n])
        self.offset += n
        return out

    def _frame(self) -> tuple[int, bytes]:
        first, second = self._read(2)
        length = second & 0x7F
        if length == 126:
            length = struct.unpack(">H", self._read(2))[0]
        elif length == 127:
            length = struct.unpack(">Q", self._read(8))[0]
        return first & 0x0F, self._read(length)

    def _send(self, opcode: int, payload: bytes) -> None:
        mask = os.urandom(4)
        n = len(payload)
        header = bytes([0x80 | opcode])
        if n < 126:
            header += bytes([0x80 | n])
        elif n < 1 << 16:
            header += bytes([0x80 | 126]) + struct.pack(">H", n)
        else:
            header += bytes([0x80 | 127]) + struct.pack(">Q", n)
        masked = bytes(b ^ mask[i % 4] for i, b in enumerate(payload))
        self.sock.sendall(header + mask + masked)

    def run(self) -> None:
        try:
            while True:
                opcode, payload = self._frame()
                if opcode == 2 and payload[:1] == b"\x01":  # message data (not time)
                    self.messages += 1
                elif opcode == 1:
                    message = json.loads(payload)
                    if message.get("op") == "advertise":
                        subs = [{"id": self.subscriptions + i, "channelId": c["id"]}
                                for i, c in enumerate(message["channels"])]
                        self.subscriptions += len(subs)
                        self._send(1, json.dumps({"op": "subscribe",
                                                  "subscriptions": subs}).encode())
                        self.ready.set()
                elif opcode == 9:
                    self._send(10, payload)
                elif opcode == 8:
                    return
        except (ConnectionError, OSError):
            return


def main() -> int:
    probe = Probe(sys.argv[1])
    thread = threading.Thread(target=probe.run, daemon=True)
    thread.start()
    probe.ready.wait(10)
    print("ready", flush=True)
    sys.stdin.read()  # until the benchmark closes our input
    print(probe.messages, flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
