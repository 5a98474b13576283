"""The test host of orchestrator/fmubuild/c/fmi2_host.c in Python: the same command language, through ctypes.

    python fmi2_host.py BINARY.so [--serve] < script

A Python host has Python running when the FMU loads, so the FMU uses that interpreter (the case
of fmpy, libcosimpy and ecospy). Only the standard library is imported here: the FMU's bundled
`wavecat` is what runs. See fmi2_host.c for the commands and the output lines.
"""

from __future__ import annotations

import ctypes as C
import os
import sys
import time

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
ALLOC = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)
STEPFIN = C.CFUNCTYPE(None, C.c_void_p, C.c_int)


class Callbacks(C.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", STEPFIN), ("componentEnvironment", C.c_void_p)]  # fmt: skip


def _log(env, name, status, category, message):
    text = (message or b"").decode("utf-8", "replace").replace("%%", "%").replace("\n", " ")
    print(f"LOG {status} {(category or b'').decode()} {text}", flush=True)


_libc = C.CDLL(None)
_libc.calloc.restype = C.c_void_p
_libc.calloc.argtypes = [C.c_size_t, C.c_size_t]
_libc.free.argtypes = [C.c_void_p]
_keep = [LOGGER(_log), ALLOC(lambda n, s: _libc.calloc(n, s)), FREE(lambda p: _libc.free(p))]


class Host:
    def __init__(self, binary: str):
        self.lib = C.CDLL(binary)
        self.cb = Callbacks(_keep[0], _keep[1], _keep[2], STEPFIN(0), None)
        self.c = C.c_void_p()
        self.slots = [C.c_void_p() for _ in range(8)]
        self.buffer = b""
        f = self.lib
        f.fmi2Instantiate.restype = C.c_void_p
        f.fmi2Instantiate.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.POINTER(Callbacks), C.c_int,
                                      C.c_int]  # fmt: skip
        f.fmi2FreeInstance.argtypes = [C.c_void_p]
        f.fmi2FreeInstance.restype = None

    def vr(self, items):
        return (C.c_uint * len(items))(*[int(x) for x in items])

    def command(self, line: str) -> None:
        parts = line.split()
        if not parts or parts[0].startswith("#"):
            return
        cmd, args, f, c = parts[0], parts[1:], self.lib, self.c
        if cmd == "clock":
            print(f"clock {time.monotonic():.6f}", flush=True)
            return
        if cmd == "instantiate":
            name, typ, guid, uri, logging = args

            def b(s):
                return None if s == "-" else s.encode()

            p = f.fmi2Instantiate(b(name), int(typ), b(guid), b(uri), C.byref(self.cb), 0, int(logging))
            self.c = C.c_void_p(p)
            print("instantiate", "ptr" if p else "null")
        elif cmd in ("free", "freekeep"):
            f.fmi2FreeInstance(c)
            if cmd == "free":  # freekeep: a careless host keeps the stale handle
                self.c = C.c_void_p()
            print(cmd, "done")
        elif cmd == "setup":
            td, tol, t0, sd, t1 = args
            print("setup", f.fmi2SetupExperiment(c, int(td), C.c_double(float(tol)), C.c_double(float(t0)), int(sd),
                                                  C.c_double(float(t1))))  # fmt: skip
        elif cmd in ("enter", "exit", "terminate", "reset"):
            fn = {"enter": "fmi2EnterInitializationMode", "exit": "fmi2ExitInitializationMode",
                  "reset": "fmi2Reset", "terminate": "fmi2Terminate"}[cmd]  # fmt: skip
            print(cmd, getattr(f, fn)(c))
        elif cmd in ("setreal", "setint", "setbool", "setstring"):
            vrs, vals = args[0::2], args[1::2]
            n = len(vals)
            if cmd == "setreal":
                arr = (C.c_double * n)(*[float(v) for v in vals])
                s = f.fmi2SetReal(c, self.vr(vrs), C.c_size_t(n), arr)
            elif cmd in ("setint", "setbool"):
                arr = (C.c_int * n)(*[_int32(v) for v in vals])
                s = (f.fmi2SetInteger if cmd == "setint" else f.fmi2SetBoolean)(c, self.vr(vrs), C.c_size_t(n), arr)
            else:
                arr = (C.c_char_p * n)(*[None if v == "-" else bytes.fromhex(v) for v in vals])
                s = f.fmi2SetString(c, self.vr(vrs), C.c_size_t(n), arr)
            print(cmd, s)
        elif cmd in ("getreal", "getint", "getbool", "getstring"):
            n = len(args)
            if cmd == "getreal":
                out = (C.c_double * n)()
                s = f.fmi2GetReal(c, self.vr(args), C.c_size_t(n), out)
                vals = [repr(float(v)) for v in out]
            elif cmd == "getstring":
                out = (C.c_char_p * n)()
                s = f.fmi2GetString(c, self.vr(args), C.c_size_t(n), out)
                vals = [v.decode("utf-8", "replace") if v else "" for v in out]
            else:
                out = (C.c_int * n)()
                s = (f.fmi2GetInteger if cmd == "getint" else f.fmi2GetBoolean)(c, self.vr(args), C.c_size_t(n), out)
                vals = [str(v) for v in out]
            print(cmd, s, *(vals if s <= 1 else []))
        elif cmd == "dostep":
            t, h = float(args[0]), float(args[1])
            ns = int(args[2]) if len(args) > 2 else 1
            print("dostep", f.fmi2DoStep(c, C.c_double(t), C.c_double(h), ns))
        elif cmd in ("getstate", "setstate", "freestate"):
            k = int(args[0]) & 7
            if cmd == "getstate":
                print("getstate", f.fmi2GetFMUstate(c, C.byref(self.slots[k])))
            elif cmd == "setstate":
                print("setstate", f.fmi2SetFMUstate(c, self.slots[k]))
            else:
                s = f.fmi2FreeFMUstate(c, C.byref(self.slots[k]))
                print("freestate", s, "set" if self.slots[k].value else "null")
        elif cmd == "serialize":
            k = int(args[0]) & 7
            size = C.c_size_t()
            s = f.fmi2SerializedFMUstateSize(c, self.slots[k], C.byref(size))
            if s == 0:
                buf = C.create_string_buffer(size.value or 1)
                s = f.fmi2SerializeFMUstate(c, self.slots[k], buf, size)
                self.buffer = buf.raw[: size.value]
            print("serialize", s, len(self.buffer))
        elif cmd == "deserialize":
            k = int(args[0]) & 7
            buf = C.create_string_buffer(self.buffer, len(self.buffer) or 1)
            print("deserialize", f.fmi2DeSerializeFMUstate(c, buf, C.c_size_t(len(self.buffer)),
                                                            C.byref(self.slots[k])))  # fmt: skip
        elif cmd == "getrealmany":  # one fmi2GetReal naming N values (the references in turn; default 0)
            n, cycle = int(args[0]), [int(v) for v in args[1].split(",")] if len(args) > 1 else [0]
            vrs, out = (C.c_uint * n)(), (C.c_double * n)()
            if cycle != [0]:
                vrs[:] = [cycle[i % len(cycle)] for i in range(n)]
            status = f.fmi2GetReal(c, vrs, C.c_size_t(n), out)
            print("getrealmany", status)
            if status == 0:
                total = 0.0
                for i, v in enumerate(out):
                    total += (i + 1) * v
                print(f"values {total:.17g}")
        elif cmd == "deserializesize":  # the buffer with another size: a host's mistake
            k, size = int(args[0]) & 7, int(args[1])
            buf = C.create_string_buffer(self.buffer, len(self.buffer) or 1)
            print("deserializesize", f.fmi2DeSerializeFMUstate(c, buf, C.c_size_t(size), C.byref(self.slots[k])))
        elif cmd == "patch":
            offset, data = int(args[0]), bytes.fromhex(args[1])
            data = data[: max(0, len(self.buffer) - offset)]
            self.buffer = self.buffer[:offset] + data + self.buffer[offset + len(data) :]
            print("patch", len(data))
        elif cmd == "status":
            kind = int(args[0])
            if kind == 3:
                b = C.c_int()
                print("status", f.fmi2GetBooleanStatus(c, kind, C.byref(b)), b.value)
            else:
                r = C.c_double()
                print("status", f.fmi2GetRealStatus(c, kind, C.byref(r)), repr(r.value))
        elif cmd == "rss":
            kb = next(int(line.split()[1]) for line in open("/proc/self/status") if line.startswith("VmRSS:"))
            print("rss", kb)
        elif cmd == "cycles":
            n, guid, uri, h = int(args[0]), args[1].encode(), args[2].encode(), float(args[3])
            bad = 0
            for _ in range(n):
                x = C.c_void_p(f.fmi2Instantiate(b"cycle", 1, guid, uri, C.byref(self.cb), 0, 0))
                if not x.value:
                    bad += 1
                    continue
                bad += f.fmi2SetupExperiment(x, 0, C.c_double(0), C.c_double(0), 0, C.c_double(0)) != 0
                bad += f.fmi2EnterInitializationMode(x) != 0
                bad += f.fmi2ExitInitializationMode(x) != 0
                for k in range(100):
                    bad += f.fmi2DoStep(x, C.c_double(k * h), C.c_double(h), 1) != 0
                f.fmi2Terminate(x)
                f.fmi2FreeInstance(x)
            print("cycles", bad)
        elif cmd == "debug":
            print("debug", f.fmi2SetDebugLogging(c, int(args[0]), C.c_size_t(0), None))
        else:
            print("unknown command", cmd)
        sys.stdout.flush()


def _int32(text: str) -> int:
    v = int(text)
    return (v + 2**31) % 2**32 - 2**31  # as C's (int)strtoll wraps


def main() -> int:
    args = sys.argv[1:]
    if not args or len(args) > 2 or (len(args) == 2 and args[1] != "--serve"):
        print("usage: fmi2_host.py BINARY.so [--serve] < script", file=sys.stderr)
        return 2
    host = Host(args[0])
    if len(args) == 1:
        for line in sys.stdin:
            host.command(line)
        print("end", flush=True)
        return 0
    warm = True
    while True:
        block, complete = [], False
        for line in iter(sys.stdin.readline, ""):
            if line.strip() == "run":
                complete = True
                break
            block.append(line)
        if not complete and not block:
            return 0
        pid = 0 if warm else os.fork()
        if pid == 0:
            for line in block:
                host.command(line)
            print("end", flush=True)
            if not warm:
                os._exit(0)
            host.c = C.c_void_p()
            print("trial-exit 0 0\nready", flush=True)
        else:
            _, status = os.waitpid(pid, 0)
            code = os.WEXITSTATUS(status) if os.WIFEXITED(status) else -1
            sig = os.WTERMSIG(status) if os.WIFSIGNALED(status) else 0
            print(f"trial-exit {code} {sig}\nready", flush=True)
        warm = False
        if not complete:
            return 0


if __name__ == "__main__":
    raise SystemExit(main())
