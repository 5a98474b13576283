"""The layer rules of docs/architecture.md, checked on the source tree: which package may import which.

Every ``import`` and ``from ... import`` of every module in pysrc/, fmus/ and orchestrator/ (at any
depth: lazy imports inside functions count) is resolved to its absolute module and checked against
`RULES`. Two more rules: outside the engine no module imports a private name (``_x``) of another
module, and the packed FMU's slave and the engine's users outside fmubuild/studies take the engine
only through its public API (``wavecat.orchestrator.cosim.__all__``). And the modules stand in an order:
no circle of imports (lazy ones included), and no module changes another's globals when it is imported.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
ROOTS = {"pysrc/wavecat": "wavecat", "fmus": "wavecat.fmus", "orchestrator": "wavecat.orchestrator"}
ENGINE = "wavecat.orchestrator.cosim"
BUILD = "wavecat.orchestrator.fmubuild"
STUDIES = "wavecat.orchestrator.studies"
LIBRARY_ERRORS = "wavecat.exceptions"

# package -> the wavecat packages it may import (besides itself); a package not named here is a module of
# the library (pysrc), which may import only the library.
RULES = {
    ENGINE: (LIBRARY_ERRORS,),  # FMI, no physics: of the library only its errors
    BUILD: (ENGINE, "wavecat", "wavecat.fmus", LIBRARY_ERRORS),  # the library as a whole is what it bundles
    STUDIES: (ENGINE, BUILD, "wavecat.*"),
    "wavecat.orchestrator": (ENGINE, BUILD, STUDIES, "wavecat.*"),  # cli, manifest, progress, __init__
    "wavecat.fmus": ("wavecat.*", "wavecat_fmu_support"),  # the adapters: physics, never the orchestrator
}
PACKED_SLAVE = "wavecat.fmus.wavecat_fmu_packed"  # an adapter over the engine: its public API only


def _modules():
    for root, package in ROOTS.items():
        for path in sorted((REPO / root).rglob("*.py")):
            rel = path.relative_to(REPO / root).with_suffix("")
            parts = [p for p in rel.parts if p != "__init__"]
            name = ".".join([package, *parts])
            if package == "wavecat" and parts and parts[0] in ("orchestrator", "fmus"):
                continue  # (not there: the namespaces are the other roots)
            yield name, path, path.name == "__init__.py"


def _imports(name: str, path: Path, is_package: bool):
    """(imported module, imported names or None, line) of every import in the file, absolute."""
    tree = ast.parse(path.read_text(), str(path))
    here = name if is_package else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, None, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = here.split(".")
                base = base[: len(base) - (node.level - 1)]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module == "__future__":
                continue
            yield module, [a.name for a in node.names], node.lineno


def _owner(module: str) -> str:
    """The rule that governs a wavecat module (the longest matching package of RULES), or "wavecat"."""
    for pkg in sorted(RULES, key=len, reverse=True):
        if module == pkg or module.startswith(pkg + "."):
            return pkg
    return "wavecat"


def _allowed(owner: str, target: str) -> bool:
    if _owner(target) == owner and owner != "wavecat.orchestrator":
        return True  # within its own package
    if owner == "wavecat.orchestrator" and _owner(target) == "wavecat.orchestrator":
        return True
    allowed = RULES.get(owner, ("wavecat.*",))  # the library: itself
    for rule in allowed:
        if rule.endswith(".*"):
            if _owner(target) == "wavecat" and target.startswith(rule[:-2]):
                return True
        elif target == rule or (rule != "wavecat" and target.startswith(rule + ".")):
            return True
    return False


MODULES = list(_modules())


def test_the_tree_is_what_the_rules_describe():
    names = {m for m, _, _ in MODULES}
    for required in ("wavecat.params", "wavecat.exceptions", ENGINE, ENGINE + ".algorithm", BUILD + ".pack",
                     STUDIES + ".options", "wavecat.orchestrator.cli", PACKED_SLAVE):  # fmt: skip
        assert required in names, required


@pytest.mark.parametrize("module, path, is_package", MODULES, ids=[m for m, _, _ in MODULES])
def test_each_module_imports_only_what_its_layer_may(module, path, is_package):
    owner = _owner(module)
    bad = []
    for target, names, line in _imports(module, path, is_package):
        if target in ("wavecat_fmu_support",) and owner == "wavecat.fmus":
            continue
        if not (target == "wavecat" or target.startswith("wavecat.")):
            if owner == "wavecat" and target.split(".")[0] in ("fmpy", "pythonfmu", "libcosimpy", "ecospy"):
                bad.append(f"{path.name}:{line}: the library imports {target} (it knows no FMI)")
            continue
        if module == PACKED_SLAVE and target == ENGINE:
            continue  # the slave of a packed FMU runs the engine: through its public API (checked below)
        targets = [target] if names is None else [target] + [f"{target}.{n}" for n in names]
        if not any(_allowed(owner, t) for t in targets) or (names is None and not _allowed(owner, target)):
            bad.append(f"{path.name}:{line}: {module} ({owner}) imports {target}")
        if module == PACKED_SLAVE and target.startswith(ENGINE) and target != ENGINE:
            bad.append(f"{path.name}:{line}: the packed slave imports {target}, not the engine's public API")
    assert not bad, bad


@pytest.mark.parametrize("module, path, is_package", MODULES, ids=[m for m, _, _ in MODULES])
def test_no_private_name_is_imported_from_another_module_outside_the_engine(module, path, is_package):
    if _owner(module) == ENGINE:
        return
    bad = [f"{path.name}:{line}: {n} from {target}" for target, names, line in _imports(module, path, is_package)
           for n in names or () if n.startswith("_") and not n.startswith("__") and target != module]  # fmt: skip
    assert not bad, bad


def test_the_engines_public_api_is_what_its_users_import():
    """Outside the engine, `from wavecat.orchestrator.cosim.<module> import x` is allowed only for names of the
    engine's __all__ (the submodule is then just where they live); the packed slave takes the package itself."""
    import wavecat.orchestrator.cosim as engine

    public = set(engine.__all__)
    bad = []
    for module, path, is_package in MODULES:
        if _owner(module) == ENGINE:
            continue
        for target, names, line in _imports(module, path, is_package):
            if target.startswith(ENGINE + ".") and names:
                if target.endswith(".stepper") and _owner(module) == BUILD:
                    continue
                outside = [n for n in names if n not in public]
                if outside:
                    bad.append(f"{path.name}:{line}: {', '.join(outside)} from {target}")
    assert not bad, bad


def _module_graph(modules) -> dict[str, set[str]]:
    """module -> the project's modules it imports (lazy imports and TYPE_CHECKING ones included): ``from P import
    x`` names the module ``P.x`` where there is one, else ``P`` itself."""
    known = {m for m, _, _ in modules}
    graph: dict[str, set[str]] = {m: set() for m in known}
    for module, path, is_package in modules:
        for target, names, _ in _imports(module, path, is_package):
            subs = {f"{target}.{n}" for n in names or () if f"{target}.{n}" in known}
            graph[module] |= subs
            if target in known and (names is None or len(subs) < len(names)):
                graph[module].add(target)
        graph[module].discard(module)
    return graph


def _circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, without recursion)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on.add(root)
        while work:
            v, edges = work[-1]
            w = next(edges, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(graph[w]))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                part = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    part.append(w)
                    if w == v:
                        break
                if len(part) > 1:
                    found.append(sorted(part))
    return found


def test_no_module_imports_itself_round_a_circle():
    """Every module's imports, lazy ones and those for type checking included, form no circle: a layer's modules
    stand in an order too, so each can be read (and tested) on top of those it uses."""
    circles = _circles(_module_graph(MODULES))
    assert not circles, circles


def test_the_circle_check_finds_a_lazy_circle(tmp_path):
    for name, text in {"a": "from . import b\n", "b": "def f():\n    from .c import g\n", "c": "from .a import x\n",
                       "d": "from . import a\n"}.items():  # fmt: skip
        (tmp_path / f"{name}.py").write_text(text)
    modules = [(f"pkg.{n}", tmp_path / f"{n}.py", False) for n in "abcd"]
    assert _circles(_module_graph(modules)) == [["pkg.a", "pkg.b", "pkg.c"]]


MUTATORS = {"append", "insert", "extend", "update", "setdefault", "add", "remove", "pop", "clear", "__setitem__"}


def _import_time_mutations(path: Path) -> list[str]:
    """What a module does at import (its top level, and the bodies of top-level if/try/with) to a name it imported:
    a mutating method call on it or on an attribute of it, or an assignment to an attribute or item of it."""
    tree = ast.parse(path.read_text(), str(path))
    imported = set()
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            imported |= {(a.asname or a.name).split(".")[0] for a in node.names}

    def base(expr):
        while isinstance(expr, (ast.Attribute, ast.Subscript)):
            expr = expr.value
        return expr.id if isinstance(expr, ast.Name) else None

    found, todo = [], list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.If, ast.Try, ast.With)):
            todo += node.body + getattr(node, "orelse", []) + getattr(node, "finalbody", [])
            todo += [s for h in getattr(node, "handlers", []) for s in h.body]
        elif isinstance(node, ast.Expr) and isinstance(node.value, ast.Call):
            f = node.value.func
            if isinstance(f, ast.Attribute) and f.attr in MUTATORS and base(f.value) in imported:
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)[:60]}")
            if isinstance(f, ast.Name) and f.id in ("setattr", "delattr") and base(node.value.args[0]) in imported:
                found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)[:60]}")
        elif isinstance(node, (ast.Assign, ast.AugAssign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            for t in targets:
                if isinstance(t, (ast.Attribute, ast.Subscript)) and base(t) in imported:
                    found.append(f"{path.name}:{node.lineno}: {ast.unparse(node)[:60]}")
    return found


def test_no_module_changes_another_modules_globals_at_import():
    """Importing a module changes nothing of another: no registration into an imported list or dict, no attribute
    set on an imported module (a resolver, a hook, a setting is passed where it is used)."""
    bad = [hit for _, path, _ in MODULES for hit in _import_time_mutations(path)]
    assert not bad, bad


def test_the_import_time_check_finds_a_hook(tmp_path):
    f = tmp_path / "m.py"
    f.write_text("from .cosim import HOOKS\nimport os\nfrom . import ssp\nlocal = []\nlocal.append(1)\n"
                 "if True:\n    HOOKS.append(print)\nos.environ['X'] = '1'\nssp.READER = None\n"
                 "def f():\n    HOOKS.clear()\n")  # fmt: skip
    assert [h.split(": ", 1)[0] for h in _import_time_mutations(f)] == ["m.py:9", "m.py:8", "m.py:7"]


def test_a_forbidden_import_is_caught(tmp_path):
    """The checker itself: an engine module importing physics, and a library module importing FMI, are found."""
    engine_file = tmp_path / "master.py"
    engine_file.write_text("from wavecat.params import Scenario\nfrom ..studies import compare\n")
    found = [t for t, _, _ in _imports(ENGINE + ".algorithm", engine_file, False)]
    assert found == ["wavecat.params", "wavecat.orchestrator.studies"]
    assert not _allowed(ENGINE, "wavecat.params.Scenario") and not _allowed(ENGINE, STUDIES)
    assert _allowed(ENGINE, "wavecat.exceptions") and _allowed(STUDIES, ENGINE) and not _allowed(BUILD, STUDIES)
    assert not _allowed("wavecat", "wavecat.orchestrator.cosim") and _allowed("wavecat", "wavecat.params")
    assert not _allowed("wavecat.fmus", "wavecat.orchestrator.cosim.algorithm")


@pytest.mark.parametrize("module, path, is_package", [m for m in MODULES if m[0].startswith("wavecat.orchestrator")],
                         ids=[m[0] for m in MODULES if m[0].startswith("wavecat.orchestrator")])  # fmt: skip
def test_every_orchestrator_module_declares_its_public_names(module, path, is_package):
    import importlib

    if module.endswith("__main__"):
        return
    mod = importlib.import_module(module)
    assert isinstance(getattr(mod, "__all__", None), list), f"{module} declares no __all__"
    missing = [n for n in mod.__all__ if not hasattr(mod, n)]
    assert not missing, f"{module}.__all__ names what it lacks: {missing}"


ROLE_NAMES = ("wave", "pontoon", "vessel", "controller", "comfort")  # the shipped systems' component names
LOOP_MAKERS = ("shipped_systems.py", "roles.py")  # the shipped systems themselves, and the map of roles to components


def _component_names(path: Path) -> list[str]:
    """Where a module names a shipped component: a record column ``<component>[_<end>].<variable>`` (a string or
    the start of an f-string), or a component subscript (``values["controller"]``; ``"pontoon"`` is also an
    indicator's name, so only the other four)."""
    import re

    column = re.compile(rf"^({'|'.join(ROLE_NAMES)})(_[a-z_{{}}]+)?\.[A-Za-z{{]")
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        text = None
        if isinstance(node, ast.Constant) and isinstance(node.value, str):
            text = node.value
        elif isinstance(node, ast.JoinedStr):  # its constant parts, with {} for each formatted value
            text = "".join(str(v.value) if isinstance(v, ast.Constant) else "{}" for v in node.values)
        if text is not None and column.match(text):
            found.append(f"{path.name}:{node.lineno}: {text[:40]!r}")
        if (isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant)
                and node.slice.value in ROLE_NAMES[2:] + ("wave",)):  # fmt: skip
            found.append(f"{path.name}:{node.lineno}: [{node.slice.value!r}]")
    return found


def test_no_study_module_names_a_component():
    """A study knows the loop's components by their roles (`wavecat.orchestrator.studies.roles`), so it runs on the
    quarter, half and whole vessel and on a user's system with other names; only the shipped systems' maker and the
    roles module write the shipped names."""
    bad = [hit for path in sorted((REPO / "orchestrator" / "studies").rglob("*.py")) if path.name not in LOOP_MAKERS
           for hit in _component_names(path)]  # fmt: skip
    assert not bad, bad


def test_the_component_name_check_finds_a_column_and_a_subscript(tmp_path):
    f = tmp_path / "study.py"
    f.write_text('a = data["vessel.zs_ddot"]\nb = f"wave_{end}.w"\nvalues["controller"].update(e1=1)\n'
                 'ok = {"pontoon": 1}["pontoon"], "the vessel.", f"{vessel}.acc"\n')  # fmt: skip
    assert sorted(h.split(": ", 1)[1] for h in _component_names(f)) == ["'vessel.zs_ddot'", "'wave_{}.w'",
                                                                          "['controller']"]  # fmt: skip


def test_importing_the_package_and_its_cli_costs_no_control_library():
    """`import wavecat` gives its names on first use (PEP 562) and the command line imports no python-control,
    scipy.signal or scipy.stats until a command needs them: `wavecat --version` and `--help` stay quick."""
    import subprocess

    code = ("import sys, wavecat, wavecat.orchestrator.cli; "
            "print(sorted(m for m in ('control', 'scipy.stats') if m in sys.modules))")  # fmt: skip
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and r.stdout.strip() == "[]", r.stdout + r.stderr
    import wavecat

    assert set(wavecat.__all__) == set(wavecat._EXPORTS) and callable(wavecat.lqr_design)
