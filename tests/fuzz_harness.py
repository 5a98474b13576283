"""FMU fuzz harness: trials as a host would run them, each in its own process, in a C and a Python host.

A trial is a script of FMI calls (orchestrator/fmubuild/c/fmi2_host.c's language). A host server
(`fmi2_host --serve`, or tests/native/fmi2_host.py) loads the FMU's binary once, warms the runtime
up, and forks a child for every trial, so a crash ends that trial only and is seen as its signal.
The C host runs under ``env -i``: no Python in the process, no LD_PRELOAD, no PYTHONPATH.

Outcome of a trial (`classify`):

- ``crash``: the child died (signal) or did not finish its script;
- ``fatal``: a call returned fmi2Fatal;
- ``unlogged``: a call returned fmi2Error without logging an error message (a call on the NULL
  instance of a failed fmi2Instantiate is exempt: there is no logger to tell);
- ``silent``: a value the variable does not accept went through every call with fmi2OK, or a
  getter returned a non-finite Real with fmi2OK;
- ``error``: a clean fmi2Error (the call logged why);
- ``ok``: an acceptable value, accepted.

``python tests/fuzz_harness.py --fmus build/fmus`` (make fuzz) runs the whole grid, every FMU x
every model it can be (`configurations`: the pontoon's linear spring, gas spring and floating water)
x every variable x every value x {before, after initialization} in both hosts, plus random call
sequences, and prints the table of outcomes per FMU and host.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import re
import shutil
import subprocess
import sys
import tempfile
import xml.etree.ElementTree as ET
import zipfile
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from wavecat.pontoon import MODES, RADIATION

HERE = Path(__file__).resolve().parent
PY_HOST = HERE / "native" / "fmi2_host.py"
OUTCOMES = ("crash", "fatal", "unlogged", "silent", "error", "ok")
SANITIZER_REPORT = re.compile(r"ERROR: AddressSanitizer|runtime error:|ERROR: LeakSanitizer")
"""A sanitizer's report on a host's stderr (``--sanitize``: the table's last column counts them)."""

REAL_VALUES = ("nan", "inf", "-inf", "0", "-1", "1e300", "-1e300", "5e-324", "1e-300")
INTEGER_VALUES = ("0", "-1", "1", "2147483647", "-2147483648")
BOOLEAN_VALUES = ("0", "1", "2", "-1", "255")
STRING_VALUES = ("", b"nonsense".hex(), "ff", "c0af", "eda080", "41" * 3000)  # hex bytes: '', text, not UTF-8
# (0xff; the overlong c0 af; the surrogate ed a0 80), 3000 x 'A'
STRING_OPTIONS = {"mode": MODES, "radiation": RADIATION, "geometry": ("closed", "paper"),
                  "actuator": ("ideal", "pneumatic"), "schedule": ("zero-delay", "jacobi", "libcosim", "ecos"),
                  "wave_model": ("eq3", "spectral", ""), "feedback": ("state", "output"),
                  "force_at": ("pontoon", "strut"), "strut_actuator": ("active", "dissipative")}  # fmt: skip
"""The valid values of the String parameters (a packed FMU's "pontoon.mode" is its member's "mode"; WaveSource's empty
wave_model leaves the choice to its wave_model_number)."""
CONFIGURING = ("mode", "feedback", "force_at", "strut_actuator")
"""The String parameters that choose the model (the pontoon's linear spring, gas spring or floating water; the
controller's state or output feedback and where its force acts; the strut's actuator): the value grid runs once in
each of their options (`configurations`). A packed FMU's members run in their system's model (the controller's
feedback and force as its system binds them)."""
BOUND_BY_SYSTEM = ("feedback", "force_at")


@dataclass
class Variable:
    name: str
    vr: int
    type: str
    causality: str
    lo: float = -math.inf
    hi: float = math.inf
    start: str | None = None


@dataclass
class FmuUnderTest:
    name: str
    folder: Path
    guid: str
    step: float
    variables: list[Variable] = field(default_factory=list)

    @property
    def binary(self) -> Path:
        return self.folder / "binaries" / "linux64" / f"{self.name}.so"

    @property
    def uri(self) -> str:
        return (self.folder / "resources").as_uri()

    @property
    def outputs(self) -> list[Variable]:
        return [v for v in self.variables if v.causality == "output" and v.type == "Real"]


def load_fmu(fmu: Path, dest: Path) -> FmuUnderTest:
    """Extract `fmu` into `dest` and read what the fuzz needs from its modelDescription.xml."""
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    root = ET.parse(dest / "modelDescription.xml").getroot()
    ex = root.find("DefaultExperiment")
    step = float(ex.get("stepSize")) if ex is not None and ex.get("stepSize") else 1e-3
    out = FmuUnderTest(root.find("CoSimulation").get("modelIdentifier"), dest, root.get("guid"), step)
    for sv in root.find("ModelVariables"):
        typed = sv[0]
        lo, hi = typed.get("min"), typed.get("max")
        out.variables.append(Variable(sv.get("name"), int(sv.get("valueReference")), typed.tag, sv.get("causality"),
                                      float(lo) if lo else -math.inf, float(hi) if hi else math.inf,
                                      typed.get("start")))  # fmt: skip
    return out


def compile_c_host(out_dir: Path, sanitize: bool = False) -> Path:
    from wavecat.orchestrator.fmubuild.native import build_host

    return build_host(out_dir / "fmi2_host", sanitize=sanitize)


# -- trials -------------------------------------------------------------------------------------------
def _hex(text: str) -> str:
    return text.encode().hex() if text else "-" if text is None else ""


def value_cases(var: Variable) -> list[tuple[str, str, bool]]:
    """(label, the value as the host command takes it, whether the variable accepts it)."""
    if var.type == "Real":
        out = []
        for v in REAL_VALUES:
            x = float(v)
            out.append((v, v, math.isfinite(x) and var.lo <= x <= var.hi))
        return out
    if var.type == "Integer":
        return [(v, v, var.lo <= int(v) <= var.hi) for v in INTEGER_VALUES]
    if var.type == "Boolean":
        return [(v, v, v in ("0", "1")) for v in BOOLEAN_VALUES]
    options = STRING_OPTIONS.get(var.name.rsplit(".", 1)[-1], ())
    cases = [(f"'{o}'", o.encode().hex(), True) for o in options]
    for raw in STRING_VALUES:
        label = f"hex:{raw[:12]}" if raw else "''"
        try:
            text = bytes.fromhex(raw).decode("utf-8")
        except UnicodeDecodeError:
            text = None
        cases.append((label, raw if raw else "00", text is not None and text in options))
    return cases


def set_command(var: Variable, value: str) -> str:
    kind = {"Real": "setreal", "Integer": "setint", "Boolean": "setbool", "String": "setstring"}[var.type]
    return f"{kind} {var.vr} {value}"


def configurations(fmu: FmuUnderTest) -> list[tuple[str, list[str]]]:
    """The models the value grid runs in: ``("", [])`` (the FMU as it starts), and for every other option of a
    model-choosing String parameter (`CONFIGURING`) its label and the call that sets it."""
    out: list[tuple[str, list[str]]] = [("", [])]
    for v in fmu.variables:
        short = v.name.rsplit(".", 1)[-1]
        packed_feedback = short in BOUND_BY_SYSTEM and "." in v.name
        if v.type == "String" and v.causality == "parameter" and short in CONFIGURING and not packed_feedback:
            out += [
                (f"{v.name}={o}", [set_command(v, o.encode().hex())]) for o in STRING_OPTIONS[short] if o != v.start
            ]
    return out


def value_trial(fmu: FmuUnderTest, var: Variable, value: str, phase: str, config: Sequence[str] = ()) -> list[str]:
    """In the model `config` (the calls of one of `configurations`), set `value` before or after initialization,
    then initialize, step twice, read every output."""
    h = fmu.step
    lines = [f"instantiate fuzz 1 {fmu.guid} {fmu.uri} 0", *config]
    if phase == "before":
        lines.append(set_command(var, value))
    lines += ["setup 0 0 0 0 0", "enter", "exit"]
    if phase == "after":
        lines.append(set_command(var, value))
    lines += [f"dostep 0 {h!r}", f"dostep {h!r} {h!r}"]
    lines.append("getreal " + " ".join(str(v.vr) for v in fmu.outputs))
    lines.append("free")
    return lines


SEQUENCE_CALLS = ("setup", "enter", "exit", "dostep", "dostep", "dostep-bad", "terminate", "reset", "getstate",
                  "setstate", "freestate", "serialize", "deserialize", "setreal", "getreal", "getreal", "status",
                  "debug", "setbool", "setstring")  # fmt: skip


def sequence_trial(fmu: FmuUnderTest, rng: random.Random, length: int = 25) -> list[str]:
    """A random sequence of calls in any order (most of them illegal in the state they hit)."""
    h, t = fmu.step, 0.0
    lines = [f"instantiate fuzz 1 {fmu.guid} {fmu.uri} {rng.choice((0, 1))}"]
    settable = [v for v in fmu.variables if v.causality != "output"]
    for _ in range(length):
        call = rng.choice(SEQUENCE_CALLS)
        if call == "setup":
            lines.append(
                f"setup {rng.choice((0, 1))} 1e-6 0 {rng.choice((0, 1))} {rng.choice(('10', '0', '-1', 'nan'))}"
            )
        elif call == "dostep":
            lines.append(f"dostep {t!r} {h!r}")
            t += h
        elif call == "dostep-bad":
            lines.append(f"dostep {rng.choice(('nan', 'inf', '-1', repr(t + 5 * h), repr(t)))} "
                         f"{rng.choice(('0', '-1e-3', 'nan', '1e300', repr(h)))} {rng.choice((0, 1, 7))}")  # fmt: skip
        elif call in ("getstate", "setstate", "freestate", "serialize", "deserialize"):
            lines.append(f"{call} {rng.randrange(3)}")
        elif call == "setreal":
            var = rng.choice([v for v in settable if v.type == "Real"])
            lines.append(f"setreal {var.vr} {rng.choice(REAL_VALUES + ('1', '0.5'))}")
        elif call == "setbool":
            lines.append(f"setbool {rng.randrange(len(fmu.variables) + 2)} {rng.choice(BOOLEAN_VALUES)}")
        elif call == "setstring":
            lines.append(f"setstring {rng.randrange(len(fmu.variables) + 2)} {rng.choice(STRING_VALUES[1:])}")
        elif call == "getreal":
            lines.append("getreal " + " ".join(str(v.vr) for v in rng.sample(fmu.outputs, k=len(fmu.outputs))))
        elif call == "status":
            lines.append(f"status {rng.choice((2, 3, 0))}")
        elif call == "debug":
            lines.append(f"debug {rng.choice((0, 1, 2))}")
        else:
            lines.append(call)
    lines.append("free")
    return lines


# -- hosts --------------------------------------------------------------------------------------------
@dataclass
class Trial:
    lines: list[str]
    code: int
    signal: int


class Server:
    """A host process that forks a child per trial (see the module docstring)."""

    def __init__(self, kind: str, fmu: FmuUnderTest, c_host: Path | None = None, c_env: tuple[str, ...] = (),
                 py_env: dict[str, str] | None = None, stderr: Path | None = None):  # fmt: skip
        if kind == "c":
            cmd, env = ["env", "-i", *c_env, str(c_host), str(fmu.binary), "--serve"], None
        else:
            cmd, env = [sys.executable, str(PY_HOST), str(fmu.binary), "--serve"], dict(os.environ, **(py_env or {}))
        self.kind, self.fmu = kind, fmu
        self._stderr = open(stderr, "a") if stderr else None  # noqa: SIM115 - closed in close()
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, env=env,
                                     cwd=fmu.folder, errors="replace", stderr=self._stderr)  # fmt: skip
        warm = self.run([f"instantiate warm 1 {fmu.guid} {fmu.uri} 0", "free"])
        if "instantiate ptr" not in warm.lines:
            raise RuntimeError(f"{kind} host cannot instantiate {fmu.name}: {warm.lines}")

    @property
    def alive(self) -> bool:
        return self.proc.poll() is None

    def run(self, script: list[str]) -> Trial:
        try:
            self.proc.stdin.write("\n".join(script) + "\nrun\n")
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            code = self.proc.wait()
            return Trial([], code if code >= 0 else 0, -code if code < 0 else 0)
        lines = []
        for line in iter(self.proc.stdout.readline, ""):
            line = line.rstrip("\n")
            if line == "ready":
                break
            lines.append(line)
        else:
            code = self.proc.wait()
            return Trial(lines, code if code >= 0 else 0, -code if code < 0 else 0)  # the server itself died
        code, sig = (int(x) for x in lines.pop().split()[1:3])
        return Trial(lines, code, sig)

    def close(self) -> None:
        if self.proc.poll() is None:
            self.proc.stdin.close()
            self.proc.wait(timeout=30)
        if self._stderr:
            self._stderr.close()


def classify(trial: Trial, acceptable: bool = True) -> str:
    """The outcome of a trial (module docstring)."""
    if trial.signal or trial.code or "end" not in trial.lines:
        return "crash"
    logged_error, any_error, null = False, False, False
    for line in trial.lines:
        parts = line.split()
        if not parts:
            continue
        if parts[0] == "LOG":
            logged_error = logged_error or (len(parts) > 1 and parts[1] in ("3", "4"))
            continue
        if parts[0] in ("instantiate", "free", "freekeep", "end"):
            if line == "instantiate null":
                if not logged_error:
                    return "unlogged"
                any_error = True
            null = line == "instantiate null"  # calls on a NULL instance: fmi2Error, with no logger to tell
            logged_error = False
            continue
        status = int(parts[1]) if len(parts) > 1 and parts[1].lstrip("-").isdigit() else 0
        if status == 4:
            return "fatal"
        if status == 3:
            if not (logged_error or null):
                return "unlogged"
            any_error = True
        if parts[0] == "getreal" and status <= 1 and any(not math.isfinite(float(v)) for v in parts[2:]):
            return "silent"
        logged_error = False
    if any_error:
        return "error"
    return "ok" if acceptable else "silent"


# -- the long form (make fuzz) ------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--fmus", type=Path, default=HERE.parent / "build" / "fmus")
    parser.add_argument("--sequences", type=int, default=200, help="random call sequences per FMU and host")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, help="also write the table as JSON and Markdown here")
    parser.add_argument(
        "--folder",
        default="dé %41 folder",
        help="name of the extraction folder (default: a non-ASCII character and a '%%')",
    )
    parser.add_argument("--c-env", nargs="*", default=[], metavar="VAR=VALUE",
                        help="environment of the C host (default none; FMUs of stock pythonfmu need LD_PRELOAD of "
                        "libpython and PYTHONPATH)")  # fmt: skip
    parser.add_argument("--sanitize", action="store_true",
                        help="run the FMUs' native layer built under AddressSanitizer and "
                        "UndefinedBehaviorSanitizer (a sanitized C host; the Python host with the sanitizers "
                        "preloaded) and count their reports")  # fmt: skip
    parser.add_argument(
        "--process",
        choices=("in", "out"),
        default=None,
        help="WAVECAT_PROCESS for both hosts (out: every instance in a worker process)",
    )
    parser.add_argument("--sample", type=int, default=0, metavar="K",
                        help="K value cases per variable (drawn with --seed) instead of all of them; with --process "
                        "out each trial starts a worker, so the whole grid takes hours")  # fmt: skip
    args = parser.parse_args(argv)
    from wavecat.orchestrator.fmubuild.fmu_build import sanitized_fmu
    from wavecat.orchestrator.fmubuild.native import build_native, sanitizer_env

    tmp = Path(tempfile.mkdtemp(prefix="wavecat_fuzz_"))
    table: Counter = Counter()
    reports: Counter = Counter()
    findings: list[str] = []
    c_env, py_env = tuple(args.c_env), None
    if args.sanitize:
        c_env += tuple(f"{k}={v}" for k, v in sanitizer_env().items())
        py_env = sanitizer_env(preload=True)
    if args.process:
        c_env += (f"WAVECAT_PROCESS={args.process}",)
        py_env = {**(py_env or {}), "WAVECAT_PROCESS": args.process}
    try:
        c_host = compile_c_host(tmp, sanitize=args.sanitize)
        native = build_native(tmp / "sanitized-native", sanitize=True) if args.sanitize else None
        for fmu_path in sorted(args.fmus.glob("*.fmu")):
            if native is not None:
                fmu_path = sanitized_fmu(fmu_path, tmp / "sanitized" / fmu_path.name, native)
            fmu = load_fmu(fmu_path, tmp / args.folder / fmu_path.stem)
            for kind in ("c", "python"):
                log = tmp / f"{fmu.name}-{kind}.stderr"

                def start(kind=kind, log=log, fmu=fmu) -> Server:
                    return Server(kind, fmu, c_host, c_env, py_env, log if args.sanitize else None)

                try:
                    server = start()
                except RuntimeError as exc:  # the host cannot even instantiate the FMU
                    findings.append(f"{fmu.name} {kind}: {exc}")
                    table[fmu.name, kind, "crash"] += 1
                    continue
                rng = random.Random(args.seed)
                for where, config in configurations(fmu):
                    chosen = where.split("=")[0]
                    for var in [v for v in fmu.variables if v.causality != "output" and v.name != chosen]:
                        cases = value_cases(var)
                        if args.sample:
                            cases = rng.sample(cases, min(args.sample, len(cases)))
                        for label, value, ok in cases:
                            for phase in ("before", "after"):
                                if not server.alive:  # a crash outside a forked trial: a new host for the next
                                    server = start()
                                outcome = classify(server.run(value_trial(fmu, var, value, phase, config)), ok)
                                table[fmu.name, kind, outcome] += 1
                                if outcome not in ("ok", "error"):
                                    findings.append(f"{fmu.name} {kind} {where + ' ' if where else ''}"
                                                    f"{var.name}={label} {phase}: {outcome}")  # fmt: skip
                for _ in range(args.sequences):
                    if not server.alive:
                        server = start()
                    script = sequence_trial(fmu, rng)
                    outcome = classify(server.run(script))
                    table[fmu.name, kind, outcome] += 1
                    if outcome not in ("ok", "error"):
                        findings.append(f"{fmu.name} {kind} sequence: {outcome}\n  " + "\n  ".join(script))
                server.close()
                if args.sanitize:
                    text = log.read_text(errors="replace") if log.exists() else ""
                    reports[fmu.name, kind] = len(SANITIZER_REPORT.findall(text))
                    if reports[fmu.name, kind]:
                        findings.append(f"{fmu.name} {kind}: sanitizer reports\n{text[-6000:]}")
                print(f"{fmu.name} ({kind} host): " + ", ".join(f"{o} {table[fmu.name, kind, o]}" for o in OUTCOMES)
                      + (f", sanitizer reports {reports[fmu.name, kind]}" if args.sanitize else ""),
                      flush=True)  # fmt: skip
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    rows = sorted({(f, k) for f, k, _ in table})
    san = " | sanitizer reports" if args.sanitize else ""
    md = ["| FMU | host | trials | crashes | fatal | unlogged errors | silent acceptances | clean errors | "
          f"accepted{san} |",
          "|---|---|---|---|---|---|---|---|---|" + ("---|" if san else "")]  # fmt: skip
    for f, k in rows:
        n = sum(table[f, k, o] for o in OUTCOMES)
        md.append(f"| {f} | {k} | {n} | " + " | ".join(str(table[f, k, o]) for o in OUTCOMES)
                  + (f" | {reports[f, k]}" if san else "") + " |")  # fmt: skip
    print("\n".join(md))
    for line in findings[:50]:
        print(line)
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "fuzz.md").write_text("\n".join(md) + "\n")
        data = [{"fmu": f, "host": k, **{o: table[f, k, o] for o in OUTCOMES},
                 **({"sanitizer_reports": reports[f, k]} if args.sanitize else {})} for f, k in rows]  # fmt: skip
        (args.out / "fuzz.json").write_text(json.dumps({"table": data, "findings": findings}, indent=1) + "\n")
    return 1 if findings else 0


if __name__ == "__main__":
    raise SystemExit(main())
