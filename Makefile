# demo-audit: `make help` lists the targets.
SHELL := /bin/bash
PY := .venv/bin/python
OUT ?= outputs
SEEDS ?= 10
JOBS ?= 2
# Training precision of every sweep: auto (bf16 where this CPU measured it >= 1.5x faster, else fp32), fp32, bf16
PRECISION ?= auto
export RERUN_ANALYTICS := 0
export PYTHONHASHSEED := 0

# The reported grid uses 10 seeds (0..9, docs/decisions.md: seeds); SEEDS=3 is the paper's protocol, seeds 42,0,7;
# any other N runs seeds 0..N-1.
ifeq ($(SEEDS),3)
SEED_LIST := 42,0,7
else
SEED_LIST := range(0,$(SEEDS))
endif

.PHONY: help setup test lint bench validate paper sweep aggregate notebooks view headline robustness claims-map severity dose policy-class fetch length followup followup-sweep fit readings jigsaws clean

help:  ## list the targets
	@grep -E '^[a-z-]+:.*## ' $(MAKEFILE_LIST) | awk -F':.*## ' '{printf "  make %-11s %s\n", $$1, $$2}'

.venv/.installed: requirements.txt pyproject.toml
	python3 -m venv .venv
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	$(PY) -m pip install --quiet --no-deps -e .
	.venv/bin/rerun analytics disable >/dev/null 2>&1 || true
	touch $@

setup: .venv/.installed  ## create .venv with the pinned dependencies and the system Chromium (the book's browser test)
	@bash scripts/install-chromium.sh

TEST_WORKERS ?= 2
test: setup  ## run the test suite (what CI runs) on $(TEST_WORKERS) workers, each module on one
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadscope --no-loadscope-reorder

lint: setup  ## ruff check and ruff format --check
	.venv/bin/ruff check .
	.venv/bin/ruff format --check .

bench: setup  ## speed and size benchmarks (ratios and medians)
	$(PY) -m study.bench --outputs $(OUT)/bench

validate: setup  ## instrument check: each gripper model x learner, clean and each injector at 40% -> $(OUT)/validate
	$(PY) -m study.validate --outputs $(abspath $(OUT)) --jobs $(JOBS)

sweep: setup  ## the paper grid with the batched launcher, seeds 0..9 (SEEDS=3 -> the paper's 42,0,7)
	@echo "== [1/3] paper grid: 2 regimes x 9 conditions x seeds $(SEED_LIST) -> $(OUT)/runs"
	$(PY) -m study.run -m +experiment=paper 'seed=$(SEED_LIST)' paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)

aggregate: setup  ## gather results into $(OUT)/results.parquet
	$(PY) -m study.aggregate --outputs $(abspath $(OUT))

notebooks: setup  ## execute the notebooks on $(OUT) and build the book; prints its index.html
	@echo "== [3/3] notebooks -> the book in $(OUT)/paper/html"
	$(PY) -m study.report.book --outputs $(abspath $(OUT)) --jobs $(JOBS)

paper: sweep  ## set up, run the paper grid, aggregate, build the book (the last line: its index.html)
	@echo "== [2/3] aggregate"
	$(MAKE) --no-print-directory aggregate OUT=$(OUT)
	$(MAKE) --no-print-directory notebooks OUT=$(OUT)

view: setup  ## open a job's recording: make view RUN=outputs/runs/paper/structural/knn/seed=42
	@test -n "$(RUN)" || { echo "usage: make view RUN=<job folder>"; exit 2; }
	@test -f "$(RUN)/recording.rrd" || { echo "no recording in $(RUN): a job with rerun=off or stage=detect writes none; pick a job folder that holds recording.rrd"; exit 2; }
	.venv/bin/rerun "$(RUN)/recording.rrd"

headline: setup  ## rewrite the README's headline table from $(OUT)/results.parquet
	$(PY) -m study.report.headline --outputs $(abspath $(OUT)) --readme README.md

robustness: claims-map severity dose  ## the robustness study (docs/decisions.md): claims map, severity, dose; resumable
	@echo "== robustness: done; make notebooks OUT=$(OUT) draws its pages"

claims-map: setup  ## the paper grid at 10 seeds under each instrument variant (360 jobs)
	@echo "== claims map: 2 instruments x 2 regimes x 9 conditions x seeds 0..9 -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=robustness paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)

severity: setup  ## detection only: 5 injectors x 5 severities x 7 metrics x seeds 0..9 (1750 jobs)
	@echo "== severity: stage=detect -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=severity paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)

dose: setup  ## none: 6 regimes x 6 contamination rates x seeds 0..9; the oracle once per rate; the clean anchor (440 jobs)
	@echo "== dose: the clean anchor, the contaminated rates, the oracle's curve -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=dose regime=clean regime.contamination=0 metric=none,oracle paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=dose paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=dose regime=any_defect metric=oracle paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)

policy-class: setup  ## behaviour cloning beside policy=diffusion: dose (early release, action noise) and the diffusion grid, seeds 0..9 (320 jobs)
	@echo "== policy classes: the clean anchor, 2 classes x 2 regimes x 3 rates, the paper grid under policy=diffusion -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=policy_class regime=clean regime.contamination=0 paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=policy_class paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=paper 'seed=range(0,10)' policy=diffusion paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)

fetch: setup  ## the paper grid on MuJoCo's Fetch pick-and-place at seeds 0..9 and its clean-pool check (190 jobs)
	@echo "== Fetch: the clean-pool check, then 2 regimes x 9 conditions x seeds 0..9 under testbed=fetch -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=fetch regime=clean metric=none paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=fetch paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)

length: setup  ## episode length: detection on success-ended demos, whole and truncated, NumPy 10 seeds and Fetch 5 (320 detect jobs)
	@echo "== length: early release, episodes ending on success, whole and truncated -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=length paths.outputs=$(abspath $(OUT)) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=length detection.length_control=truncate detection.truncate_t=auto paths.outputs=$(abspath $(OUT)) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=length testbed=fetch 'seed=range(0,5)' paths.outputs=$(abspath $(OUT)) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=length testbed=fetch 'seed=range(0,5)' detection.length_control=truncate detection.truncate_t=auto paths.outputs=$(abspath $(OUT)) hydra.launcher.n_jobs=$(JOBS)
	$(PY) -m study.report.headline --length --outputs $(abspath $(OUT)) --readme README.md

TIMING_ENSEMBLE := metric=ensemble 'metric.members=[smoothness,gripper_timing]' 'metric.weights=[0.5,0.5]' metric.combine=weighted_raw
followup: setup  ## the follow-up's protocol (pool 80, keep 60, success-ended, truncated): NumPy 10 seeds, Fetch 5, with its timing ensemble and the N=60 checks (205 jobs)
	@echo "== follow-up protocol: the instrument at N=60, then 11 conditions -> $(OUT)/runs"
	time $(PY) -m study.run -m +experiment=followup regime=clean regime.contamination=0 metric=none paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=followup paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=followup $(TIMING_ENSEMBLE) paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=followup testbed=fetch scale.n_eval=50 regime=clean regime.contamination=0 metric=none paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=followup testbed=fetch scale.n_eval=50 'seed=range(0,5)' paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	time $(PY) -m study.run -m +experiment=followup testbed=fetch scale.n_eval=50 'seed=range(0,5)' $(TIMING_ENSEMBLE) paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS)
	$(PY) -m study.report.headline --length --outputs $(abspath $(OUT)) --readme README.md

# The follow-up repository's own sweep (unreported there): contamination x keep fraction on its 80-demo
# pool, seeds 10..14 (apart from the protocol's 0..9, where the best detector was chosen: kNN, tied with
# gripper timing at AUROC 1.000 and first in the registry's order). `none` and kNN train on the kept
# count, the oracle on min(kept, clean); "c:clean" and "k:kept" pairs of the 80-demo pool.
followup-sweep: setup  ## the follow-up's contamination x keep sweep: 4 x 3 cells x {none, kNN, oracle} x 5 seeds, NumPy (180 jobs)
	@for cc in 0.2:64 0.4:48 0.6:32 0.8:16; do for kk in 0.25:20 0.5:40 0.75:60; do \
	  c=$${cc%%:*}; clean=$${cc##*:}; k=$${kk%%:*}; kept=$${kk##*:}; oracle=$$(( kept < clean ? kept : clean )); \
	  echo "== contamination $$c, keep $$k: none and knn on $$kept demos, the oracle on $$oracle"; \
	  $(PY) -m study.run -m +experiment=followup regime.contamination=$$c curation.keep_fraction=$$k scale.n_train=$$kept metric=none,knn 'seed=range(10,15)' rerun=off paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS) || exit 1; \
	  $(PY) -m study.run -m +experiment=followup regime.contamination=$$c curation.keep_fraction=$$k scale.n_train=$$oracle metric=oracle 'seed=range(10,15)' rerun=off paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS) || exit 1; \
	done; done

fit: setup  ## fit the paper_fit reading to Tables I-II (detection only; fit seeds 1000..1004, judged on 0..9)
	time $(PY) -m study.fit --outputs $(abspath $(OUT))
	$(PY) -m study.report.headline --readings --outputs $(abspath $(OUT)) --readme README.md

readings: fit  ## the claims map under readings ours, author_code, paper_fit at 10 seeds; a job two readings share runs once (400 jobs)
	@echo "== readings: 3 readings x 2 regimes x 9 conditions x seeds 0..9, less the jobs a reading shares -> $(OUT)/runs"
	$(PY) -m study.fit.shared --outputs $(abspath $(OUT)) > $(OUT)/fit/readings_sweeps.txt
	while read -r sweep; do time $(PY) -m study.run -m +experiment=readings $$sweep paths.outputs=$(abspath $(OUT)) policy.precision=$(PRECISION) hydra.launcher.n_jobs=$(JOBS) || exit 1; done < $(OUT)/fit/readings_sweeps.txt

jigsaws: setup  ## audit a JIGSAWS root (academic research only): 3 tasks x {skill, GRS} x every offline metric -> $(OUT)/audit/jigsaws
	@test -n "$(JIGSAWS_ROOT)" || { echo "usage: make jigsaws JIGSAWS_ROOT=<root holding <Task>/kinematics/AllGestures/, or the mirror's raw/ and processed/> (docs/jigsaws.md)"; exit 2; }
	time $(PY) -m study.audit -m +audit_sweep=jigsaws dataset.path=$(abspath $(JIGSAWS_ROOT)) paths.outputs=$(abspath $(OUT))
	$(PY) -m study.report.jigsaws --outputs $(abspath $(OUT)) --readme README.md

clean:  ## remove generated outputs (keeps .venv)
	rm -rf $(OUT)
