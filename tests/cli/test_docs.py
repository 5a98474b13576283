"""The README's results table, sea-state table and equation map stay true to the code."""

import importlib
import os
import re
import subprocess
import sys

import pytest

from wavecat.orchestrator.studies.paper_tables import results_markdown

MAKE_README_SEASTATE = ["seastate", "--preset", "wamv-12m", "--state", "3", "4", "5", "--speed-kn", "30", "--heading",
                        "head", "--water", "floating", "--operability"]  # fmt: skip
"""What `make readme` runs for the README's sea-state table (and `make run` into results/wamv-12m): the 12 m craft
at full scale on the floating water, with the speed each suspension holds."""
MAKE_README_HEADINGS = ["seastate", "--preset", "wamv-12m", "--vessel", "whole", "--state", "3", "4", "5", "--speed-kn",
                        "30", "--heading", "head", "bow", "beam", "--water", "floating", "--operability"]  # fmt: skip
"""What `make readme` runs for the README's whole-vessel table (and `make studies` into results/wamv-12m-whole): the
same craft as the whole vessel of section 2.1 in head, bow-quartering and beam seas, the quarter vessel beside it."""
MAKE_README_ACTUATORS = ["actuators", "--preset", "wamv-12m", "--state", "3", "4", "5", "--operability"]
"""What `make readme` runs for the README's actuator table (and `make studies` into results/wamv-12m-actuators)."""


def test_readme_results_table_is_current(repo):
    text = (repo / "README.md").read_text()
    block = text.split("<!-- results:begin -->\n", 1)[1].split("\n<!-- results:end -->", 1)[0]
    expected = results_markdown()
    assert block == expected, "README results are stale: python -m wavecat.orchestrator.studies.paper_tables"


def test_readme_equation_map_names_real_objects(repo):
    text = (repo / "README.md").read_text()
    table = text.split("## Paper equations → code", 1)[1].split("\n## ", 1)[0]
    names = set(re.findall(r"`(wavecat\.[\w.]+)`", table))
    assert len(names) >= 12
    for name in names:
        module, attr = name.rsplit(".", 1)
        assert hasattr(importlib.import_module(module), attr), name
    for eq in ("(2)", "(3)", "(4)", "(14)", "(15)", "(16)-(18)", "(19)", "(20)", "(21)"):
        assert f"eq {eq}" in table, eq


def test_paper_notes_cover_the_known_ambiguities(repo):
    notes = (repo / "docs" / "paper-notes.md").read_text()
    for topic in ("square-root", "R = 0.01", "Eqs (19)-(21)", "Figure 3", "Table 1", "paper-reported"):
        assert topic in notes, topic


def test_fmu_datasheets_are_current(repo):
    from wavecat.orchestrator.fmubuild.fmu_build import datasheets_markdown

    text = (repo / "docs" / "fmus.md").read_text()
    block = text.split("<!-- datasheets:begin -->\n", 1)[1].split("<!-- datasheets:end -->", 1)[0]
    hint = "docs/fmus.md is stale; regenerate with: python -m wavecat.orchestrator.fmubuild.fmu_build --datasheets"
    assert block == datasheets_markdown(), hint


def test_coupling_table_is_current(repo):
    from wavecat.orchestrator.studies.paper_tables import coupling_markdown

    text = (repo / "docs" / "coupling.md").read_text()
    assert coupling_markdown() in text, "docs/coupling.md is stale: python -m wavecat.orchestrator.studies.paper_tables"


@pytest.mark.long
def test_ga_tables_are_current(repo):
    from wavecat.orchestrator.studies.paper_tables import ga_markdown

    text = (repo / "docs" / "ga.md").read_text()
    block = text.split("<!-- ga-tables:begin -->\n", 1)[1].split("\n<!-- ga-tables:end -->", 1)[0]
    assert block == ga_markdown(), "docs/ga.md is stale: python -m wavecat.orchestrator.studies.paper_tables"


@pytest.mark.readme
def test_readme_sea_state_table_is_what_make_readme_writes(repo, fmu_dir, tmp_path):
    """The table between the README's seastate markers is the one `make readme` computes now (CI:
    make test-readme, about 8 min: three sea states, two suspensions, 200 s each at full scale, and the
    speeds each holds)."""
    from wavecat.orchestrator.studies.readme import replace_block
    from wavecat.orchestrator.studies.seastate import README_BEGIN, README_END

    cmd = [sys.executable, "-m", "wavecat.orchestrator.cli", *MAKE_README_SEASTATE, "--workers", "2", "--out",
           str(tmp_path)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir)})
    assert proc.returncode == 0, proc.stderr
    readme = (repo / "README.md").read_text()
    table = (tmp_path / "seastates.md").read_text()
    assert replace_block(readme, table, README_BEGIN, README_END) == readme, (
        "README's sea-state table is stale: run make readme"
    )


@pytest.mark.readme
def test_readme_whole_vessel_table_is_what_make_readme_writes(repo, fmu_dir, tmp_path):
    """The table between the README's heading markers is the one `make readme` computes now (CI: make test-readme;
    three sea states in three headings, two suspensions, the whole and the quarter vessel, the speeds held)."""
    from wavecat.orchestrator.studies.headings import HEADING_BEGIN, HEADING_END
    from wavecat.orchestrator.studies.readme import replace_block

    cmd = [sys.executable, "-m", "wavecat.orchestrator.cli", *MAKE_README_HEADINGS, "--workers", "2", "--out",
           str(tmp_path)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir)})
    assert proc.returncode == 0, proc.stderr
    readme = (repo / "README.md").read_text()
    table = (tmp_path / "headings.md").read_text()
    assert replace_block(readme, table, HEADING_BEGIN, HEADING_END) == readme, (
        "README's whole-vessel table is stale: run make readme"
    )


@pytest.mark.readme
def test_readme_actuator_table_is_what_make_readme_writes(repo, fmu_dir, tmp_path):
    """The table between the README's actuator markers is the one `make readme` computes now (CI: make test-readme;
    three sea states, the passive suspension and six controllers, 200 s each, and the speeds held)."""
    from wavecat.orchestrator.studies.actuators import ACTUATORS_BEGIN, ACTUATORS_END
    from wavecat.orchestrator.studies.readme import replace_block

    cmd = [sys.executable, "-m", "wavecat.orchestrator.cli", *MAKE_README_ACTUATORS, "--workers", "2", "--out",
           str(tmp_path)]  # fmt: skip
    proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, "WAVECAT_FMU_DIR": str(fmu_dir)})
    assert proc.returncode == 0, proc.stderr
    readme = (repo / "README.md").read_text()
    table = (tmp_path / "actuators.md").read_text()
    assert replace_block(readme, table, ACTUATORS_BEGIN, ACTUATORS_END) == readme, (
        "README's actuator table is stale: run make readme"
    )


def test_make_readme_runs_the_command_of_this_test(repo):
    makefile = (repo / "Makefile").read_text()
    # its own folder: the manifest of make run's seastate (no --readme) stays the run's
    seastate = f"wavecat {' '.join(MAKE_README_SEASTATE)} --workers $(WORKERS) --out $(OUT)"
    assert f"{seastate}/readme --readme README.md" in makefile
    assert (f"wavecat {' '.join(MAKE_README_HEADINGS)} --workers $(WORKERS) --out $(OUT)/readme-whole --readme "
            "README.md") in makefile  # fmt: skip
    run = makefile.split("\nrun:", 1)[1].split("\n\n", 1)[0]
    assert "--readme" not in run  # make run writes into results/ only
    assert f"{seastate}/wamv-12m\n" in run
    studies = makefile.split("\nstudies:", 1)[1].split("\n\n", 1)[0]  # the long studies: make studies, not make run
    assert "--readme" not in studies and "--vessel whole" not in run and "wavecat actuators" not in run
    assert f"wavecat {' '.join(MAKE_README_HEADINGS)} --workers $(WORKERS) --out $(OUT)/wamv-12m-whole" in studies
    assert (f"wavecat {' '.join(MAKE_README_ACTUATORS)} --workers $(WORKERS) --out $(OUT)/readme-actuators --readme "
            "README.md") in makefile  # fmt: skip
    assert f"wavecat {' '.join(MAKE_README_ACTUATORS)} --workers $(WORKERS) --out $(OUT)/wamv-12m-actuators" in studies


def test_the_analytic_ga_figures_of_docs_ga_md_are_the_codes(repo):
    """docs/ga.md's analytic GA (paper-as-printed, Table 2, linear space, seed 0): its e and fitness, rerun."""
    from wavecat.ga import ga
    from wavecat.presets import PRESETS
    from wavecat.tuning import AnalyticFitness, SearchSpace

    f, space = AnalyticFitness(PRESETS["paper-as-printed"]), SearchSpace("linear")
    res = ga(lambda Y: [ev.value for ev in f(space.weights(Y))], space.lb, space.ub, seed=0)
    e = space.weights(res.x)[0]
    text = (repo / "docs" / "ga.md").read_text()
    assert f"| analytic fitness | ({e[0]:.0f}, {e[1]:.0f}, {e[2]:.1f}) | {res.fitness:.5f} |" in text
    assert f"| {res.fitness:.5f} |\n| co-simulation, 2 worker processes |" in text


@pytest.mark.parametrize("preset", ["paper-as-printed", "wamv-12m"])
def test_the_feedback_cost_tables_are_current(repo, preset):
    from wavecat.lqg_loop import feedback_costs, feedback_markdown
    from wavecat.presets import PRESETS

    text = (repo / "docs" / "control.md").read_text()
    block = text.split(f"<!-- feedback:{preset}:begin -->\n", 1)[1].split(f"<!-- feedback:{preset}:end -->", 1)[0]
    assert block == feedback_markdown(feedback_costs(PRESETS[preset])), "docs/control.md's tables are stale"


@pytest.mark.parametrize("preset", ["paper-as-printed", "wamv-12m"])
def test_the_force_location_tables_are_current(repo, preset):
    from wavecat.lqg_loop import force_costs, force_markdown
    from wavecat.presets import PRESETS

    text = (repo / "docs" / "control.md").read_text()
    block = text.split(f"<!-- force:{preset}:begin -->\n", 1)[1].split(f"<!-- force:{preset}:end -->", 1)[0]
    assert block == force_markdown(force_costs(PRESETS[preset])), "docs/control.md's force tables are stale"


def test_a_bare_pytest_selects_what_make_test_runs(repo):
    """`pytest` with no arguments is `make test` (issue 33): pyproject's addopts leave out every declared marker, and
    the Makefile's test recipe selects nothing of its own (the targets of the markers each ask for theirs)."""
    import shlex
    import tomllib

    ini = tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["pytest"]["ini_options"]
    words = shlex.split(ini["addopts"])
    expression = words[words.index("-m") + 1]
    declared = [m.split(":", 1)[0] for m in ini["markers"]]
    assert expression == " and ".join(f"not {m}" for m in declared), expression
    make = (repo / "Makefile").read_text()
    recipe = make.split("\ntest: ", 1)[1].split("\n\n", 1)[0]
    assert "pytest" in recipe and not re.search(r" -m (?!pytest\b)", recipe), recipe
    for marker in declared:  # each marker has the target that runs it
        assert f"-m {marker}" in make or f'-m "{marker}' in make, marker


def test_the_phase_timer_logs_each_phase_passes_its_status_on_and_sums_them(repo, tmp_path):
    """`.ci/phase` (make run's timer, issue 35): a line per phase with its seconds and exit status, the command's
    status as its own, and a table whose sum is the phases' and which lists the CPU probes beside them."""
    phase, log = str(repo / ".ci" / "phase"), tmp_path / "phases.tsv"

    def run(*args):
        return subprocess.run([phase, *map(str, args)], capture_output=True, text=True, timeout=120)

    assert run("--probe", log).returncode == 0
    assert run(log, "quick one", "true").returncode == 0
    assert run(log, "slow one", "sh", "-c", "sleep 1.2; exit 3").returncode == 3
    table = run("--table", log)
    assert table.returncode == 0
    rows = [line.split("\t") for line in log.read_text().splitlines()]
    probe, quick, slow = rows
    assert probe[0] == "#probe" and 0 < float(probe[1]) < 120
    assert quick[0] == "quick one" and quick[2] == "0" and float(quick[1]) < 5
    assert slow[0] == "slow one" and slow[2] == "3" and 1.2 <= float(slow[1]) < 10
    total = round(float(quick[1]) + float(slow[1]))
    assert f"| slow one | {round(float(slow[1]))} | 3 |" in table.stdout
    assert f"| **all** | **{total}**" in table.stdout and "quick one" in table.stdout
    assert f"CPU probe (10^7 squares in CPython on one core; 1.0 s on a quiet machine): {probe[1]} s" in table.stdout
    assert (tmp_path / "phases.md").read_text() == table.stdout


def _layout_paths(repo):
    """The paths docs/architecture.md's layout names (its block "one line per file": a line's indent nests it in
    the folder above; "a, b" names two; {a,b} and * expand)."""
    text = (repo / "docs" / "architecture.md").read_text()
    block = text.split("## The layout, one line per file", 1)[1].split("```", 2)[1]
    names, stack = set(), []
    for line in block.splitlines()[1:]:
        indent = len(line) - len(line.lstrip())
        if not line.strip() or indent >= 30:  # a description's second line
            continue
        name = re.split(r"\s{2,}", line.strip(), maxsplit=1)[0]
        while stack and stack[-1][0] >= indent:
            stack.pop()
        for part in name.split(", "):
            words = [""]
            for piece in re.split(r"(\{[^}]*\})", part):
                alts = piece[1:-1].split(",") if piece.startswith("{") else [piece]
                words = [w + a for w in words for a in alts]
            names.update("".join(p for _, p in stack) + w for w in words)
        if name.endswith("/"):
            stack.append((indent, name))
    return names


def test_the_architecture_layout_names_every_source_file_and_only_files_that_exist(repo):
    """docs/architecture.md describes the tree as it is (issue 33): every module of the library, the FMUs, the native
    layer and the orchestrator has its line (a package's __init__ its folder's, a header its source's), every
    folder of tests/ too, and every line names what exists."""
    listed = _layout_paths(repo)
    expanded = set()
    for name in listed:
        found = [p for p in repo.glob(name.rstrip("/"))]
        assert found, f"docs/architecture.md names {name}, which does not exist"
        expanded.update(str(p.relative_to(repo)) + ("/" if p.is_dir() else "") for p in found)
    sources = [*repo.glob("pysrc/wavecat/*.py"), *repo.glob("fmus/*.py"), *repo.glob("fmus/native/*/*.[ch]"),
               *repo.glob("fmus/native/*.json"), *repo.glob("orchestrator/**/*.py"), *repo.glob("orchestrator/**/*.c"),
               *repo.glob("tests/*.py")]  # fmt: skip
    missing = []
    for path in sources:
        rel = str(path.relative_to(repo))
        folder = str(path.parent.relative_to(repo)) + "/"
        sibling = str(path.with_suffix(".c").relative_to(repo))
        covered = (rel in expanded or (path.name == "__init__.py" and folder in expanded)
                   or (path.suffix == ".h" and (sibling in expanded or folder in expanded)))  # fmt: skip
        if not covered:
            missing.append(rel)
    folders = [p for p in (repo / "tests").iterdir() if p.is_dir() and p.name != "__pycache__"]
    missing += [f"{p.relative_to(repo)}/" for p in folders if f"{p.relative_to(repo)}/" not in expanded]
    assert missing == [], missing
