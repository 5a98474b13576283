"""A worker process the host cannot trust: the FMU's own worker behind a relay that misbehaves on purpose.

Installed as an extraction's ``binaries/linux64/wavecat_worker`` (the real one beside it as ``wavecat_worker.real``),
it starts the real worker on a socket of its own and relays every frame between it and the host (fd 3), except
where $WAVECAT_HOSTILE (``MODE`` or ``MODE:OP``) says to misbehave; OP is a wire operation number
(fmus/native/wavecat_wire.h: 2 fmi2Instantiate, 10 fmi2GetReal, 24 fmi2DoStep):

``hello-garbage``  the first frame announces 0x7fffff00 bytes of garbage
``hello-silent``   no first frame at all (the host's start-up bound must end the wait)
``empty:OP``       OP's reply is fmi2OK with nothing else: no values
``extra:OP``       OP's reply with four bytes more than it should have
``flood:OP``       OP's reply announces 2**20 log messages
``huge:OP``        OP's reply announces a frame of 2**30 + 8 bytes (more than any frame may be)
``die:OP``         the relay exits instead of answering OP
``slow:OP``        OP's reply comes after 30 s
"""

from __future__ import annotations

import os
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
    _send(host, hello)
    while True:
        request = _recv(host)
        if request is None:
            break
        (code,) = struct.unpack_from("<I", request)
        _send(ours, request)
        reply = _recv(ours)
        if reply is None:
            break
        if code != op:
            _send(host, reply)
            continue
        if mode == "empty":
            _send(host, struct.pack("<Ii", 0, 0))
        elif mode == "extra":
            _send(host, reply + b"\0\0\0\0")
        elif mode == "flood":
            _send(host, struct.pack("<I", 1 << 20) + reply[4:])
        elif mode == "huge":
            host.sendall(struct.pack("<I", (1 << 30) + 8) + reply)
        elif mode == "die":
            child.kill()
            return 9
        elif mode == "slow":
            time.sleep(30)
            _send(host, reply)
        else:
            _send(host, reply)
    child.wait(timeout=30)
    return 0


if __name__ == "__main__":
    sys.exit(main())
