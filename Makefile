# demo-audit: `make help` lists the targets.
SHELL := /bin/bash
PY := .venv/bin/python
OUT ?= outputs
SEEDS ?= 3
JOBS ?= 2
export RERUN_ANALYTICS := 0
export PYTHONHASHSEED := 0

# SEEDS=3 is the paper's 42,0,7; any other N runs seeds 0..N-1.
ifeq ($(SEEDS),3)
SEED_LIST := 42,0,7
else
SEED_LIST := range(0,$(SEEDS))
endif

.PHONY: help setup test lint bench paper sweep aggregate notebooks view headline clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-10s %s\n", $$1, $$2}'

.venv/.installed: requirements.txt pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	.venv/bin/rerun analytics disable >/dev/null 2>&1 || true
	touch $@

setup: .venv/.installed  ## create .venv with the pinned dependencies

test: setup  ## run the test suite (what CI runs)
	$(PY) -m pytest -q

lint: setup  ## ruff check and ruff format --check
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .

bench: setup  ## speed and size benchmarks (ratios and medians)
	$(PY) -m study.bench --outputs $(OUT)/bench

sweep: setup  ## the paper grid with the batched launcher (SEEDS=3 -> 42,0,7)
	@echo "== [1/3] paper grid: 2 regimes x 9 conditions x seeds $(SEED_LIST) -> $(OUT)/runs"
	$(PY) -m study.run -m +experiment=paper 'seed=$(SEED_LIST)' paths.outputs=$(abspath $(OUT)) hydra.launcher.n_jobs=$(JOBS)

aggregate: setup  ## gather results into $(OUT)/results.parquet
	$(PY) -m study.aggregate --outputs $(abspath $(OUT))

notebooks: setup  ## execute the notebooks on $(OUT) and export HTML to $(OUT)/paper
	@echo "== [3/3] notebooks -> $(OUT)/paper"
	$(PY) -m study.report.book --outputs $(abspath $(OUT))

paper: sweep  ## set up, run the paper grid, aggregate, execute and export the notebooks
	@echo "== [2/3] aggregate"
	$(MAKE) --no-print-directory aggregate OUT=$(OUT)
	$(MAKE) --no-print-directory notebooks OUT=$(OUT)
	@echo "== done: open $(OUT)/paper/index.html"

view: setup  ## open a job's recording: make view RUN=outputs/runs/paper/structural/knn/seed=42
	@test -n "$(RUN)" || { echo "usage: make view RUN=<job folder>"; exit 2; }
	.venv/bin/rerun "$(RUN)/recording.rrd"

headline: setup  ## rewrite the README's headline table from $(OUT)/results.parquet
	$(PY) -m study.report.headline --outputs $(abspath $(OUT)) --readme README.md

clean:  ## remove generated outputs (keeps .venv)
	rm -rf $(OUT)
