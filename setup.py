"""Build hook: the wheel carries the FMUs' native layer compiled for the Python that builds it.

Everything else is declared in pyproject.toml. When a wheel is built (``pip install .``, ``pip
wheel``, ``python -m build``, also from the sdist), ``build_py`` compiles fmus/native (the loader,
the bridge against this Python's headers, the process object, the worker) into
``wavecat/fmus/native/prebuilt/`` and the stepping kernel beside its source, so an installed
package builds its FMUs on first use without a compiler (orchestrator/fmubuild/fmu_home.py). The wheel
is therefore a platform wheel (cpXY-cpXY-linux_x86_64): the bridge is bound to one Python minor
version. An editable install compiles nothing here; a checkout's ``make fmus`` compiles.
"""

import hashlib
import json
import os
import shutil
import subprocess
import sys
import sysconfig
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

ROOT = Path(__file__).resolve().parent
NATIVE = ROOT / "fmus" / "native"
BUILD = json.loads((NATIVE / "build.json").read_text())  # the files, sources and flags make fmus uses too


def _cc() -> str:
    cc = os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc")
    if not cc:
        sys.exit("building the wavecat wheel needs a C compiler (gcc or cc) for the FMUs' native layer")
    include = sysconfig.get_paths()["include"]
    if not (Path(include) / "Python.h").is_file():
        sys.exit(f"building the wavecat wheel needs the Python headers (Python.h in {include})")
    return cc


class BuildPyWithNative(build_py):
    def run(self):
        super().run()
        if self.editable_mode:
            return
        cc = _cc()
        out = Path(self.build_lib) / "wavecat" / "fmus" / "native" / "prebuilt"
        out.mkdir(parents=True, exist_ok=True)
        include = sysconfig.get_paths()["include"]
        for target, t in BUILD["targets"].items():
            flags = [*BUILD["cflags"], f"-I{NATIVE / 'fmi2'}", f"-I{NATIVE}", *t["flags"]]
            flags += [f"-I{include}"] if t["python"] else []
            subprocess.run([cc, *flags, "-o", str(out / target), *(str(NATIVE / f) for f in t["sources"]),
                            *BUILD["libs"]], check=True)  # fmt: skip
        facts = {"python_version": f"{sys.version_info.major}.{sys.version_info.minor}", "platform": "linux64"}
        (out / "prebuilt.json").write_text(json.dumps(facts) + "\n")
        # the stepping kernel, named by its source's hash as orchestrator/cosim/stepper.py looks for it
        source = ROOT / "orchestrator" / "cosim" / "c" / "wavecat_stepper.c"
        name = f"wavecat_stepper_{hashlib.sha256(source.read_bytes()).hexdigest()[:16]}.so"
        kernel = Path(self.build_lib) / "wavecat" / "orchestrator" / "cosim" / "c" / name
        subprocess.run([cc, "-O2", "-shared", "-fPIC", "-fvisibility=hidden", "-o", str(kernel), str(source), "-lm"],
                       check=True)  # fmt: skip


class BinaryDistribution(Distribution):
    """A platform wheel: it carries compiled code for one Python and one platform."""

    def has_ext_modules(self):
        return True


setup(cmdclass={"build_py": BuildPyWithNative}, distclass=BinaryDistribution)
