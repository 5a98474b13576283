"""Every result file a study writes is strict JSON, through one writer (`studies.result.write_json`)."""

import ast
import json
import math
from collections import namedtuple
from pathlib import Path

import numpy as np

from wavecat.orchestrator.studies import result
from wavecat.orchestrator.studies.result import to_json, write_json

STUDIES = Path(result.__file__).resolve().parent


def _strict(text):
    def refuse(word):
        raise AssertionError(f"not strict JSON: {word}")

    return json.loads(text, parse_constant=refuse)


def test_write_json_writes_what_to_json_prints_nan_and_infinities_as_null(tmp_path):
    Pair = namedtuple("Pair", "a b")
    data = {"msi": math.nan, "rows": [Pair(1.5, -math.inf), np.float32(0.25)], "arr": np.array([1.0, np.nan]),
            "where": tmp_path, 3: (1, 2)}  # fmt: skip
    written = _strict(write_json(tmp_path / "r.json", data).read_text())
    assert written == _strict(to_json(data))
    assert written == {"msi": None, "rows": [{"a": 1.5, "b": None}, 0.25], "arr": [1.0, None], "where": str(tmp_path),
                       "3": [1, 2]}  # fmt: skip
    assert (tmp_path / "r.json").read_text().endswith("}\n")


STATE_FILES = {("optimize.py", "write_atomic(self.config, json.dumps(saved, indent=2))"),
               ("optimize.py", "write_atomic(self.checkpoint, json.dumps({'state': json.loads(state.to_json()), "
                               "'log': rows, 'seconds': seconds}))"),
               ("regress/runner.py", "spec.write_text(json.dumps(case.spec()))")}  # fmt: skip
"""What is written by hand: the GA's own state, read back by `--resume` (its config and checkpoint: Python reads
its NaN back as NaN), and the case a regression worker reads (a file of a temporary folder, no result)."""


def test_no_study_writes_a_json_file_but_through_write_json():
    """A file written from `json.dumps` (`x.write_text(json.dumps(...))`, `json.dump(..., fh)`, any call that
    hands a file writer a `json.dumps`) in a study module would bypass the strict writer."""
    found = set()
    for path in sorted(STUDIES.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text())):
            if not isinstance(node, ast.Call):
                continue
            dumps = any(isinstance(a, ast.Call) and ast.unparse(a.func) == "json.dumps" for a in node.args)
            writes = isinstance(node.func, ast.Attribute) and node.func.attr == "write_text" or \
                ast.unparse(node.func) in ("write_atomic", "json.dump")  # fmt: skip
            if writes and (dumps or ast.unparse(node.func) == "json.dump"):
                found.add((str(path.relative_to(STUDIES)), ast.unparse(node)))
    assert found == STATE_FILES
