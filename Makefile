# ste-bench: every entry point a newcomer needs.  `make demo` and `make test` work on a fresh machine.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
DEMO_AGENT ?= infotaxis
DEMO_ENV   ?= 2
DEMO_EPISODES ?= 40

.PHONY: install warm demo test test-slow bench lint clean-cache clean-scratch tables figures results

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[dev,drl,ray]'
	$(BIN)/python -m ste_bench.warm_kernels --quiet
	touch $(STAMP)

install: $(STAMP)  ## create .venv, install ste-bench with the dev, drl (torch 2.13.0 CPU) and ray extras, compile the kernels

warm: $(STAMP)  ## compile the Numba kernels into their cache again (after `make clean-cache` or a kernel edit)
	$(BIN)/python -m ste_bench.warm_kernels

demo: $(STAMP)  ## a short evaluation on the frozen env2 scenarios (results under results/_scratch/)
	$(BIN)/ste-bench run --agent $(DEMO_AGENT) --env $(DEMO_ENV) --episodes $(DEMO_EPISODES) \
		--workers 2 --out results/_scratch/demo

# The tests start ~100 `python -m ste_bench.cli` subprocesses; with bytecode writing on (an empty
# PYTHONDONTWRITEBYTECODE overrides a shell that sets it) each loads ste_bench's .pyc instead of compiling
# its sources again (~0.2 s of CPU each), and pytest keeps its rewritten test modules between runs.
test: $(STAMP)  ## the default test run: everything but the `slow` end-to-end tests and the benchmarks (its time: README.md)
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest

test-slow: $(STAMP)  ## the `slow` end-to-end tests the default run leaves out (CI runs both)
	PYTHONDONTWRITEBYTECODE= $(BIN)/python -m pytest -m slow

WORKERS ?= 2
SPEC    ?= paper_tables/specs/paper.toml
results: $(STAMP)  ## every cell of SPEC: train what is missing, evaluate what is stale, skip the rest (resumes; DRY=1: the plan only; BACKEND=ray)
	NUMBA_NUM_THREADS=1 $(BIN)/ste-bench sweep --spec $(SPEC) --workers $(WORKERS) --backend $(or $(BACKEND),local) \
		$(if $(DRY),--dry-run) $(SWEEP_ARGS)

tables: $(STAMP)  ## paper_tables/: Tables III-VI and the stop-rule table (Markdown, LaTeX) from results/; never simulates
	$(BIN)/ste-bench tables

figures: $(STAMP)  ## paper_tables/figures/: the paper's Figs. 1b, 4-7 (PNG, PDF) from results/; simulates a few episodes, never trains
	NUMBA_NUM_THREADS=1 $(BIN)/ste-bench figures --results results --out paper_tables/figures

bench: $(STAMP)  ## pytest-benchmark suites: each kernel against its NumPy twin in the same run
	NUMBA_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python -m pytest benchmarks -n 0 --benchmark-only \
		--benchmark-columns=min,median,mean,max,rounds --benchmark-sort=name

lint: $(STAMP)
	$(BIN)/ruff check ste_bench tests benchmarks

clean-cache:  ## drop Numba's compiled-kernel cache (do this after editing any kernel: see ste_bench/_jit.py)
	find ste_bench -name '*.nbi' -delete -o -name '*.nbc' -delete

clean-scratch:
	rm -rf results/_scratch
