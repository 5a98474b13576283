# wavecat: the two commands of the README are `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
OUT    ?= results

.PHONY: venv test run bench lint clean

venv: $(STAMP)

# Idempotent: rebuilt only when the project's dependency declaration changes.
$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "wavecat needs Python >= 3.11, found " + sys.version.split()[0])'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

test: venv
	$(PY) -m pytest

# The main job on embedded defaults: passive vs LQR table (section 5) for both presets,
# and the Figure-3 pontoon-stiffness sweep (PNG + CSV) in $(OUT)/.
run: venv
	$(VENV)/bin/wavecat analyze --preset paper-as-printed
	$(VENV)/bin/wavecat analyze --preset paper-reported
	$(VENV)/bin/wavecat kp-sweep --out $(OUT)

bench: venv
	$(PY) -m wavecat.orchestrator.bench --out $(OUT)/bench

lint: venv
	$(VENV)/bin/ruff check pysrc orchestrator tests
	$(VENV)/bin/ruff format --check pysrc orchestrator tests

clean:
	rm -rf build $(OUT) .pytest_cache
