"""A worker process the host cannot trust: the FMU's own worker behind a relay that misbehaves on purpose.

Installed as an extraction's ``binaries/linux64/wavecat_worker`` (the real one beside it as ``wavecat_worker.real``),
it starts the real worker on a socket of its own and relays every frame between it and the host (fd 3), except
where $WAVECAT_HOSTILE (``MODE`` or ``MODE:OP``) says to misbehave; OP is a wire operation number
(fmus/native/remote/wavecat_wire.h: 2 fmi2Instantiate, 10 fmi2GetReal, 24 fmi2DoStep):

``hello-garbage``  the first frame announces 0x7fffff00 bytes of garbage
``hello-silent``   no first frame at all (the host's start-up bound must end the wait)
``empty:OP``       OP's reply is fmi2OK with nothing else: no values
``extra:OP``       OP's reply with four bytes more than it should have
``flood:OP``       OP's reply announces 2**20 log messages
``huge:OP``        OP's reply announces a frame of 2**30 + 8 bytes (more than any frame may be)
``die:OP``         the relay exits instead of answering OP
``slow:OP``        OP's reply comes after 30 s
``scribble:OP``    OP's reply is right, then the relay overwrites it with random bytes for a second (channel only:
                   the host must have copied it before it checked it)
``claim``          the hello says the channel is mapped, though the relay maps none (the host gave none)
``shrink``         the relay tries to shrink the channel's memory file to nothing, then relays faithfully (the
                   file is sealed: a host that mapped it must never fault on it)

With $WAVECAT_HOSTILE_CHANNEL=1 the relay speaks the host's shared-memory channel (fmus/native/remote/wavecat_channel.h:
it maps fd 4 and says so in the hello) instead of the socket, and misbehaves there; the real worker behind it
always speaks the socket. With $WAVECAT_HOSTILE_REPORT set the relay appends what it did to that file (the channel
mapped and its capacity; the shrink's outcome).
"""

from __future__ import annotations

import ctypes
import mmap
import os
import select
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path


def _recv(sock: socket.socket) -> bytes | None:
    head = _exact(sock, 4)
    if head is None:
        return None
    (n,) = struct.unpack("<I", head)
    return _exact(sock, n)


def _exact(sock: socket.socket, n: int) -> bytes | None:
    out = b""
    while len(out) < n:
        part = sock.recv(n - len(out))
        if not part:
            return None
        out += part
    return out


def _send(sock: socket.socket, payload: bytes) -> None:
    sock.sendall(struct.pack("<I", len(payload)) + payload)


class Channel:
    """The worker's side of the host's channel (wavecat_channel.h), polled (this side never sleeps on the futex, so
    the host never has to wake it; the host sleeps on its own and is woken here)."""

    HEADER, REQ_SEQ, REQ_LEN, REP_SEQ, REP_LEN, HOST_SLEEPS, ON_SOCKET = 4096, 64, 68, 192, 196, 256, 0xFFFFFFFF

    def __init__(self, fd: int, host: socket.socket):
        self.map = mmap.mmap(fd, os.fstat(fd).st_size)
        (self.capacity,) = struct.unpack_from("<I", self.map, 8)
        self.host, self.received, self.sent = host, 0, 0
        self.futex = ctypes.addressof(ctypes.c_uint32.from_buffer(self.map, self.REP_SEQ))
        self.libc = ctypes.CDLL(None, use_errno=True)

    def _word(self, offset: int) -> int:
        return struct.unpack_from("<I", self.map, offset)[0]

    def recv(self) -> bytes | None:
        want = (self.received + 1) & 0xFFFFFFFF
        while self._word(self.REQ_SEQ) != want:
            ready, _, _ = select.select([self.host], [], [], 0.0002)
            if ready and self.host.recv(1, socket.MSG_PEEK | socket.MSG_DONTWAIT) == b"":
                return None  # the host is gone
        self.received = want
        n = self._word(self.REQ_LEN)
        if n == self.ON_SOCKET:
            return _recv(self.host)
        return bytes(self.map[self.HEADER : self.HEADER + n])

    def send(self, payload: bytes, length: int | None = None) -> None:
        """A reply in the channel (`length`: the length to announce instead of the payload's)."""
        area = self.HEADER + self.capacity
        if len(payload) <= self.capacity:
            self.map[area : area + len(payload)] = payload
        self.publish(len(payload) if length is None else length)

    def publish(self, length: int) -> None:
        struct.pack_into("<I", self.map, self.REP_LEN, length)
        self.sent = (self.sent + 1) & 0xFFFFFFFF
        struct.pack_into("<I", self.map, self.REP_SEQ, self.sent)  # x86-64 keeps the stores in order
        if self._word(self.HOST_SLEEPS):
            self.libc.syscall(202, ctypes.c_void_p(self.futex), 1, 1, None, None, 0)  # SYS_futex, FUTEX_WAKE

    def scribble(self, seconds: float) -> None:
        end, area = time.monotonic() + seconds, self.HEADER + self.capacity
        while time.monotonic() < end:
            self.map[area : area + 256] = os.urandom(256)
            struct.pack_into("<I", self.map, self.REP_LEN, struct.unpack("<I", os.urandom(4))[0])


def _report(line: str) -> None:
    if path := os.environ.get("WAVECAT_HOSTILE_REPORT"):
        with open(path, "a") as f:
            f.write(line + "\n")


def main() -> int:
    mode, _, op = os.environ.get("WAVECAT_HOSTILE", "").partition(":")
    op = int(op) if op else -1
    host = socket.socket(fileno=3)
    if mode == "hello-garbage":
        host.sendall(struct.pack("<I", 0x7FFFFF00) + os.urandom(4096))
        time.sleep(60)
        return 0
    if mode == "hello-silent":
        time.sleep(60)
        return 0
    ours, theirs = socket.socketpair()
    real = Path(__file__).with_name("wavecat_worker.real")
    loader = sys.argv[1]
    # the real worker's socket on its fd 3 (fd 3 here is the host's: kept open for the dup, then replaced)
    child = subprocess.Popen([str(real), loader], pass_fds=(3, theirs.fileno()), stdin=subprocess.DEVNULL,
                             preexec_fn=lambda: os.dup2(theirs.fileno(), 3))  # fmt: skip
    theirs.close()
    hello = _recv(ours)
    if hello is None:
        return 3
    channel = Channel(4, host) if os.environ.get("WAVECAT_HOSTILE_CHANNEL") == "1" else None
    if channel is not None:
        _report(f"channel mapped, capacity {channel.capacity}")
    if mode == "shrink":
        try:
            os.ftruncate(4, 0)
            _report("shrunk")
        except OSError as e:
            _report(f"shrink refused: {e.strerror}")
    if channel is not None or mode == "claim":
        hello = hello[:-4] + struct.pack("<i", 1)  # the last word of the hello: the channel is mapped
    _send(host, hello)
    recv, send = (channel.recv, channel.send) if channel else (lambda: _recv(host), lambda b: _send(host, b))
    while True:
        request = recv()
        if request is None:
            break
        (code,) = struct.unpack_from("<I", request)
        _send(ours, request)
        reply = _recv(ours)
        if reply is None:
            break
        if code != op:
            send(reply)
            continue
        if mode == "empty":
            send(struct.pack("<Ii", 0, 0))
        elif mode == "extra":
            send(reply + b"\0\0\0\0")
        elif mode == "flood":
            send(struct.pack("<I", 1 << 20) + reply[4:])
        elif mode == "huge" and channel:
            channel.send(reply, length=channel.capacity + 8)  # more than the channel holds, not on the socket
        elif mode == "huge":
            host.sendall(struct.pack("<I", (1 << 30) + 8) + reply)
        elif mode == "die":
            child.kill()
            return 9
        elif mode == "slow":
            time.sleep(30)
            send(reply)
        elif mode == "scribble" and channel:
            channel.send(reply)
            channel.scribble(1.0)
        else:
            send(reply)
    child.wait(timeout=30)
    return 0


if __name__ == "__main__":
    sys.exit(main())
