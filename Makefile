# wavecat: the two commands of the README are `make run` and `make test`.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
OUT    ?= results
WORKERS ?= $(shell nproc 2>/dev/null || echo 2)
# Each phase of make run timed (.ci/phase): its seconds into $(OUT)/run-phases.tsv, the table at the end.
PHASE := ./.ci/phase $(OUT)/run-phases.tsv

FMU_DIR := build/fmus
# The FMUs and the packed systems: the rows of orchestrator/fmubuild/registry.py, as the registry itself lists them
# (it imports nothing, so it answers before the venv exists).
FMU_NAMES := $(shell $(PYTHON) orchestrator/fmubuild/registry.py plain)
FMUS := $(FMU_NAMES:%=$(FMU_DIR)/%.fmu)
PACKED_NAMES := $(shell $(PYTHON) orchestrator/fmubuild/registry.py packed)
PACKED := $(PACKED_NAMES:%=$(FMU_DIR)/%.fmu)
FMU_SOURCES := $(wildcard fmus/*.py fmus/native/*/*.c fmus/native/*/*.h fmus/native/build.json pysrc/wavecat/*.py) orchestrator/fmubuild/fmu_build.py orchestrator/fmubuild/fmu_home.py pyproject.toml

.PHONY: venv fmus fmus-portable list-fmus tune test test-hosts test-install test-readme test-long readme run studies bench lint clean regression regression-update modelica fuzz radiation

venv: $(STAMP)

# Idempotent: rebuilt only when the project's dependency declaration or its pins (constraints.txt) change.
$(STAMP): pyproject.toml constraints.txt
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "wavecat needs Python >= 3.11, found " + sys.version.split()[0])'
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c constraints.txt -e '.[test]'
	touch $(STAMP)

# The FMUs of the registry (pythonfmu + completed modelDescription + the native FMI layer, fmus/native); needs gcc
# and the Python headers.
# ... and the shipped semi-active and passive systems packed as one FMU each (wavecat pack).
fmus: $(FMUS) $(PACKED)

$(FMUS) &: $(FMU_SOURCES) $(STAMP)
	$(PY) -m wavecat.orchestrator.fmubuild.fmu_build --out $(FMU_DIR)

$(PACKED) &: $(FMUS) $(wildcard orchestrator/*.py orchestrator/*/*.py orchestrator/*/c/*.c orchestrator/systems/*.ssd)
	$(PY) -m wavecat.orchestrator.fmubuild.pack --out $(FMU_DIR)

# The names of the FMUs and of the packed systems, as the Makefile reads them from the registry.
list-fmus:
	@echo $(FMU_NAMES) $(PACKED_NAMES)

# The FMUs and the packed ones with a Python runtime inside (resources/python): they run on a
# Linux x86-64 machine without Python (glibc no older than this one's); sizes and instantiate
# times in build/fmus-portable/report.md.
fmus-portable: venv fmus
	$(PY) -m wavecat.orchestrator.fmubuild.portable --fmus $(FMU_DIR) --out build/fmus-portable --report

# Two pytest workers, one per core of the machines it runs on; a file's tests stay in one worker (its
# module fixtures run once). TEST_WORKERS=0 runs them in this process.
TEST_WORKERS ?= $(shell nproc 2>/dev/null || echo 2)
# The 15 slowest tests are listed at the end (what to move out when make test nears its 8 minutes).
test: venv fmus
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile --durations=15

# The package as a user installs it: an sdist of the tracked files, a wheel built from it in a fresh venv
# (the native layer compiled in), installed with the pins; then, with only that venv on PATH (no gcc) and
# an empty HOME, the FMUs built once into the user cache and simulate, export, pack, compare, seastate,
# optimize and fmpy simulate outside any checkout (CI runs it; about 8 min, most of it pip).
test-install: venv fmus
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) $(PY) -m pytest -m install tests/fmubuild/test_install.py

# The FMUs in Python hosts of other versions (venvs of pyenv's 3.12, 3.13 and a bare 3.11 with only
# fmpy, made once per run), the portable packed FMU in a 3.12 host with the build Python hidden, and
# regression references out of process, libcosim and Ecos on the same files, and the hostile hosts: the
# native layer from many threads and re-entrant loggers, the FMUs out of process and behind a hostile worker,
# the bounded fuzz of every FMU in a Python and a C host (CI runs it after make test; about 8 min). The tests
# also marked long stay make test-long's.
test-hosts: venv fmus
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile -m "hosts and not long" --durations=15

# The main job on embedded defaults, into $(OUT)/ only (each folder gets a manifest.json): passive vs
# LQR table (section 5) for both presets from the analytic model, the Figure-3 sweep, and the FMU
# co-simulation of passive vs semi-active on the same wave with the paper's optimum for both presets
# (Figures 16-17, JSON, CSV), the paper's GA (Table 2) over FMU co-simulations for both presets:
# Figures 15-17 and the RMS table against the paper's values in $(OUT)/optimize-<preset>/; the
# gas-spring pontoon's Figures 8, 11 (synthetic test data) and 12, the pneumatic actuator-lag study,
# the sea-state table (sea states 3, 4, 5 at 30 kn in head seas: plain RMS, ISO 2631-1 comfort and
# motion sickness, time in the air, validity) on the paper's water and on the floating pontoon
# ($(OUT)/floating: buoyancy that only pushes, radiation, water entry; docs/seas.md), the 12 m craft at
# full scale on the floating pontoon with the speed each suspension holds ($(OUT)/wamv-12m; make readme
# writes that table into README.md), and the shipped systems as
# self-contained .ssp archives (SSP 1.0, FMUs inside). How long each phase takes: README.md. The two long
# studies of the whole 12 m craft are make studies' (below).
run: venv fmus
	@rm -f $(OUT)/run-phases.tsv
	@./.ci/phase --probe $(OUT)/run-phases.tsv
	@$(PHASE) 'analyze paper-as-printed' $(VENV)/bin/wavecat analyze --preset paper-as-printed
	@$(PHASE) 'analyze paper-reported' $(VENV)/bin/wavecat analyze --preset paper-reported
	@$(PHASE) 'kp-sweep' $(VENV)/bin/wavecat kp-sweep --out $(OUT)
	@$(PHASE) 'compare paper-as-printed' $(VENV)/bin/wavecat compare --preset paper-as-printed --workers $(WORKERS) --out $(OUT)
	@$(PHASE) 'compare paper-reported' $(VENV)/bin/wavecat compare --preset paper-reported --workers $(WORKERS) --out $(OUT)
	@$(PHASE) 'optimize paper-as-printed' $(VENV)/bin/wavecat optimize --preset paper-as-printed --workers $(WORKERS) --force --out $(OUT)/optimize-paper-as-printed
	@$(PHASE) 'optimize paper-reported' $(VENV)/bin/wavecat optimize --preset paper-reported --workers $(WORKERS) --force --out $(OUT)/optimize-paper-reported
	@$(PHASE) 'pontoon curves' $(VENV)/bin/wavecat pontoon curves --out $(OUT)
	@$(PHASE) 'pontoon compare' $(VENV)/bin/wavecat pontoon compare --measured docs/data/compression_test_synthetic.csv --out $(OUT)
	@$(PHASE) 'pontoon lag-study' $(VENV)/bin/wavecat pontoon lag-study --workers $(WORKERS) --out $(OUT)
	@$(PHASE) 'seastate linear' $(VENV)/bin/wavecat seastate --state 3 4 5 --speed-kn 30 --heading head --workers $(WORKERS) --out $(OUT)
	@$(PHASE) 'seastate floating' $(VENV)/bin/wavecat seastate --state 3 4 5 --speed-kn 30 --heading head --water floating --workers $(WORKERS) --out $(OUT)/floating
	@$(PHASE) 'seastate wamv-12m' $(VENV)/bin/wavecat seastate --preset wamv-12m --state 3 4 5 --speed-kn 30 --heading head --water floating --operability --workers $(WORKERS) --out $(OUT)/wamv-12m
	@$(PHASE) 'export .ssp' sh -c '$(VENV)/bin/wavecat export passive -o $(OUT)/passive.ssp && $(VENV)/bin/wavecat export semi_active -o $(OUT)/semi_active.ssp && $(VENV)/bin/wavecat export semi_active_single_rate -o $(OUT)/semi_active_single_rate.ssp && $(VENV)/bin/wavecat export semi_active_comfort -o $(OUT)/semi_active_comfort.ssp'
	@./.ci/phase --probe $(OUT)/run-phases.tsv
	@$(PHASE) --table $(OUT)/run-phases.tsv

# The long studies of the 12 m craft, into $(OUT)/ with manifests (make readme writes the same tables into
# README.md): the whole vessel of section 2.1 in head, bow and beam seas with the speed each suspension holds
# (18 studies, the quarter vessel beside each), and the actuator table (six controllers, each row with its speed
# held). Timed as make run is: $(OUT)/studies-phases.md. An hour and more on 2 cores: README.md.
STUDY_PHASE := ./.ci/phase $(OUT)/studies-phases.tsv
studies: venv fmus
	@rm -f $(OUT)/studies-phases.tsv
	@./.ci/phase --probe $(OUT)/studies-phases.tsv
	@$(STUDY_PHASE) 'seastate wamv-12m whole' $(VENV)/bin/wavecat seastate --preset wamv-12m --vessel whole --state 3 4 5 --speed-kn 30 --heading head bow beam --water floating --operability --workers $(WORKERS) --out $(OUT)/wamv-12m-whole
	@$(STUDY_PHASE) 'actuators wamv-12m' $(VENV)/bin/wavecat actuators --preset wamv-12m --state 3 4 5 --operability --workers $(WORKERS) --out $(OUT)/wamv-12m-actuators
	@./.ci/phase --probe $(OUT)/studies-phases.tsv
	@$(STUDY_PHASE) --table $(OUT)/studies-phases.tsv

# The weights of the actuator table's controllers, tuned by the GA over co-simulations of the 12 m craft
# (orchestrator/studies/actuator_tuning.py; about 25 min on two cores): writes orchestrator/studies/tuned.py.
tune: venv fmus
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) $(PY) -m wavecat.orchestrator.studies.actuator_tuning --out results/wamv-12m-tuning
	$(VENV)/bin/ruff format -q orchestrator/studies/tuned.py

# The long studies of the suite (marker long): the 2000 s single-rate co-simulations against the
# Lyapunov RMS (both systems, one per core), the GA's log10-vs-linear reliability over ten seeds, the 2005 s
# cross-check at 1 ms, the GA tables of docs/ga.md recomputed, the portable build, valgrind on the layer's exit,
# the bounded sanitized fuzz, the C-host exits, the out-of-process stress and the heaviest studies (about 15 min;
# CI leaves it out to keep within its time).
test-long: venv fmus
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) $(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile -m long

# The README's tables from the code: the sea-state table (the 12 m craft, as make run's results/wamv-12m, about 8 min)
# and the results table (python -m wavecat.orchestrator.studies.paper_tables writes docs/ga.md's; the README's
# is checked by make test). make test-readme checks the three tables, two at a time (40 min and more on 2 cores;
# CI leaves it out to keep within its time).
readme: venv fmus
	$(VENV)/bin/wavecat seastate --preset wamv-12m --state 3 4 5 --speed-kn 30 --heading head --water floating --operability --workers $(WORKERS) --out $(OUT)/readme --readme README.md
	$(VENV)/bin/wavecat seastate --preset wamv-12m --vessel whole --state 3 4 5 --speed-kn 30 --heading head bow beam --water floating --operability --workers $(WORKERS) --out $(OUT)/readme-whole --readme README.md
	$(VENV)/bin/wavecat actuators --preset wamv-12m --state 3 4 5 --operability --workers $(WORKERS) --out $(OUT)/readme-actuators --readme README.md

test-readme: venv fmus
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) $(PY) -m pytest -n $(TEST_WORKERS) --dist load -m readme tests/cli/test_docs.py

# The Modelica package checked with rumoca alone (also part of make test).
modelica: venv
	$(PY) -m pytest -m "" tests/physics/test_modelica.py

# The pontoon's heave radiation: Capytaine's added mass and damping at the model's draft, and its fitted state
# space, into pysrc/wavecat/hydro_coefficients.py (committed; the FMUs and the library read it; about 35 s).
radiation: venv
	$(PY) -m wavecat.hydro_bem

# Co-simulation regression: tests/regression is a folder of cases as any user's (docs/regression.md); JUnit
# XML and a report with a plot per failing variable in $(OUT)/regression (also part of make test:
# tests/studies/regress/test_project_cases.py).
regression: venv fmus
	$(VENV)/bin/wavecat regress check tests/regression --fmus $(FMU_DIR) --workers $(WORKERS) \
		--junit $(OUT)/regression/junit.xml --report $(OUT)/regression

# The only way to change the references: say what changes, then rewrite them (review the diff before committing).
regression-update: venv fmus
	$(VENV)/bin/wavecat regress update tests/regression --fmus $(FMU_DIR) --workers $(WORKERS)

# The long fuzz of the FMUs (tests/fuzz_harness.py): the whole grid of values x variables x phases x models
# (the pontoon's linear, gas and floating water)
# and random call sequences in a C host (env -i) and a Python host, the table in $(OUT)/fuzz/; the
# same grid with the native layer under AddressSanitizer and UndefinedBehaviorSanitizer (its table,
# with a column of sanitizer reports, in $(OUT)/fuzz-sanitized/); the hostile-host cases (threads: 50
# rounds; re-entrant loggers; huge steps; foreign states) plain and sanitized; a sample of the grid with
# every instance in a worker process (2 values per variable, 20 sequences: a trial starts a worker) and
# 100 instances alive at once, 1000 instantiate/free cycles out of process; then the property tests with
# 400 examples each and 200 clean C-host exits, and the property tests once more with 40 examples each and
# every instance of both hosts in a worker process.
fuzz: venv fmus
	$(PY) tests/fuzz_harness.py --fmus $(FMU_DIR) --out $(OUT)/fuzz
	$(PY) tests/fuzz_harness.py --fmus $(FMU_DIR) --out $(OUT)/fuzz-sanitized --sanitize --sequences 50
	$(PY) tests/fuzz_harness.py --fmus $(FMU_DIR) --out $(OUT)/fuzz-out-of-process --process out --sample 2 --sequences 20
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) WAVECAT_MANY=100 WAVECAT_CYCLES=1000 WAVECAT_HOSTS_FULL=1 $(PY) -m pytest -m "" -s tests/native/test_out_of_process.py
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) WAVECAT_THREAD_ROUNDS=50 $(PY) -m pytest -m "" -n $(TEST_WORKERS) tests/native/test_native_hostile.py
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) WAVECAT_THREAD_ROUNDS=10 WAVECAT_SANITIZE=1 $(PY) -m pytest -m "" -n $(TEST_WORKERS) tests/native/test_native_hostile.py
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) WAVECAT_FUZZ_EXAMPLES=400 WAVECAT_EXIT_RUNS=200 $(PY) -m pytest -m "" tests/fmus/test_fmu_fuzz.py
	WAVECAT_FMU_DIR=$(abspath $(FMU_DIR)) WAVECAT_FUZZ_EXAMPLES=40 WAVECAT_FUZZ_PROCESS=out $(PY) -m pytest -m "" -n $(TEST_WORKERS) tests/fmus/test_fmu_fuzz.py -k any_

bench: venv fmus
	$(PY) -m wavecat.orchestrator.studies.bench --out $(OUT)/bench --fmus $(FMU_DIR)

lint: venv
	$(VENV)/bin/ruff check pysrc orchestrator fmus tests setup.py
	$(VENV)/bin/ruff format --check pysrc orchestrator fmus tests setup.py

clean:
	rm -rf build $(OUT) .pytest_cache
