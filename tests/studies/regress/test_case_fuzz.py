"""Any case file, experiment and reference a user may write: read as a case or refused as one
`MalformedCase` (file and line), never another exception (hypothesis)."""

import json
import math
import string

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wavecat.orchestrator.studies.regress import CASE_KEYS, MalformedCase, read_cases

SCALARS = st.one_of(
    st.integers(-10, 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.sampled_from(["WaveSource", "w", "w_dot", "exact", "funnel", "statistic", "rms", "zero-delay", "x.fmu", ""]),
    st.text(string.printable, max_size=8),
)
VALUES = st.one_of(SCALARS, st.lists(SCALARS, max_size=3))
RULE = st.dictionaries(st.sampled_from(["kind", "rel_tol", "abs_tol", "atolx", "rtoly", "statistics", "window",
                                        "junk"]), VALUES, max_size=4)  # fmt: skip


def toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf") if math.isinf(v) else repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    return "[" + ", ".join(toml_value(x) for x in v) + "]"


@st.composite
def case_files(draw):
    keys = draw(st.lists(st.sampled_from([*CASE_KEYS, *CASE_KEYS, "other"]), unique=True, max_size=5))
    lines = [f"target = {toml_value(draw(st.sampled_from(['WaveSource', 'Nope', 'a/b.fmu', 3])))}"]
    lines.append(f"variables = {toml_value(draw(st.sampled_from([['w'], ['w', 'w_dot'], ['h'], [], 'w'])))}")
    tables = []
    for key in keys:
        if key in ("target", "variables"):
            continue
        if key in ("rule", "start_values", "steps"):
            body = draw(RULE if key == "rule" else st.dictionaries(st.sampled_from(["seed", "wave.seed", "x"]), SCALARS,
                                                                   max_size=2))  # fmt: skip
            tables.append(f"[{key}]\n" + "\n".join(f"{json.dumps(k)} = {toml_value(v)}" for k, v in body.items()))
        elif key == "rules":
            var = draw(st.sampled_from(["w", "w_dot", "h"]))
            body = draw(RULE)
            tables.append(f'[rules."{var}"]\n' + "\n".join(f"{k} = {toml_value(v)}" for k, v in body.items()))
        else:
            lines.append(f"{key} = {toml_value(draw(VALUES))}")
    good_opt, good_ref = (
        "StartTime, 0\nStopTime, 1\nStepSize, 0.01\nRelTol, 1e-6\n",
        '"time","w","w_dot"\n0,0,0\n1,0,0\n',
    )
    opt = draw(st.sampled_from([good_opt] * 6 + ["StopTime, 1\n",
                                "StartTime, 0\nStopTime, -1\nStepSize, 0.01\n", "garbage\n", ""]))  # fmt: skip
    ref = draw(st.sampled_from([good_ref] * 3 + ['"time","w"\n0,0\n1,0\n', '"time","w","w_dot"\n0,0,0\n1,1,nan\n',
                                '"time","w","w_dot"\n0,0,0\n0.5,0\n', "", '"w","time"\n0,0\n']))  # fmt: skip
    return "\n".join(lines) + "\n\n" + "\n\n".join(tables) + "\n", opt, ref


@settings(
    max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(files=case_files())
def test_any_case_folder_is_a_case_or_one_malformed_case_error(files, tmp_path_factory, fmu_dir):
    toml, opt, ref = files
    folder = tmp_path_factory.mktemp("fuzz") / "c"
    folder.mkdir()
    (folder / "c_case.toml").write_text(toml)
    (folder / "c_ref.opt").write_text(opt)
    (folder / "c_ref.csv").write_text(ref)
    try:
        (case,) = read_cases(folder.parent, fmus=fmu_dir)
    except MalformedCase as exc:
        text = str(exc)
        assert "\n" not in text and text.startswith(str(folder)), text
        return
    assert case.variables and all(v in ("w", "w_dot") for v in case.variables)
    assert case.stop_time > case.start_time and case.timeout > 0
