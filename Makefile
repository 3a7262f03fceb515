# On a fresh machine: `make demo` (a first result in minutes), `make repro` (everything), `make test`.
SHELL  := /bin/bash
VENV   := .venv
PY     := $(VENV)/bin/python
# Two steps: CORE is what the pipeline and the viewer need (`make demo`); STAMP adds the extras the
# tests, the linter and the screenshot use (`make setup`, `make test`): ~15 s the demo need not wait for.
CORE   := $(VENV)/.installed-core
STAMP  := $(VENV)/.installed
# torch goes in first, so that resolving the project afterwards finds it satisfied. Its index is
# tools/torch_source.py's choice: TORCH_INDEX when set (CUDA 12.8:
# TORCH_INDEX=https://download.pytorch.org/whl/cu128, see README, "GPU"); with an NVIDIA GPU, pip's
# configured sources (the CUDA build); without one, the CPU build: from pip's configured sources when
# they serve it (a mirror with the +cpu wheel), else from https://download.pytorch.org/whl/cpu.
TORCH_VERSION ?= 2.13.0
TORCH_INDEX   ?=
export TORCH_INDEX
# The extras the tests exercise (Ray executor, Hydra's SLURM and joblib launchers); [robot] is for
# a machine with the UR5e and the RealSense.
EXTRAS ?= dev,ray,slurm,joblib
# The web viewer's ports (make view-web): bound to 127.0.0.1, reach them through an SSH tunnel.
WEB_PORT  ?= 9090
GRPC_PORT ?= 9876

export DVC_NO_ANALYTICS := 1
# Bytecode is written as modules are first imported, into the venv (not beside the sources), rather
# than for every installed file at install time: the install takes ~40 s less and the first stage
# compiles the ~5 s it imports. PYTHONDONTWRITEBYTECODE (set on the VM this is built on) would make
# every stage and worker process compile torch again (measured: collect_grasp 205 s against 188 s).
unexport PYTHONDONTWRITEBYTECODE
export PYTHONPYCACHEPREFIX := $(abspath $(VENV))/pycache
# dvc.yaml stages call `python`: make it the project's interpreter
export PATH := $(abspath $(VENV))/bin:$(PATH)
export PYTHONUNBUFFERED := 1

.PHONY: setup demo repro repro-clock models prune-lock full claim paper-check novel-check ppn-edge-study test test-all bench lint view view-web screenshot readme constraints clean

$(CORE): pyproject.toml constraints.txt
	test -x $(PY) || python3.11 -m venv $(VENV) || python3 -m venv $(VENV)
	$(PY) -c 'import sys; assert sys.version_info[:2] == (3, 11), f"Python 3.11 is needed (pybullet 3.2.7 has no wheels for {sys.version.split()[0]}): make clean, then run with python3.11 on PATH"'
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --no-compile torch==$(TORCH_VERSION) $$($(PY) tools/torch_source.py $(TORCH_VERSION))
	$(PY) -m pip install --quiet --no-compile -c constraints.txt -e .
	touch $(CORE)

$(STAMP): $(CORE)
	$(PY) -m pip install --quiet --no-compile -c constraints.txt -e ".[$(EXTRAS)]"
	touch $(STAMP)

setup: $(STAMP)

# make demo: a first result in minutes, training nothing. The shipped networks (models/: the default
# profile's, bit-identical to what dvc.lock names, tests/test_models.py) play two recorded episodes and
# MORE-10, MCTS-10 and the PPN on the first DEMO_CASES generated hard cases; reports/first.py puts the
# paper's rows beside them. Everything under runs/manual/first (never a DVC output).
DEMO       := runs/manual/first
DEMO_CASES ?= 3
NETS       := grasp.execution.model_dir=models/gpn grasp.planning.model_dir=models/gpn
PRIOR      := planner.prior.model_dir=models/ppn
DEMO_EVAL  := cases=hard limit=$(DEMO_CASES) trials=1 record=none resume=false $(NETS)
demo: $(CORE)
	@echo "== [1/6] one recorded MORE-10 episode -> $(DEMO)/demo/more"
	$(PY) -m pipelines.demo planner=more $(NETS) $(PRIOR) out=$(DEMO)/demo/more
	@echo "== [2/6] one recorded MCTS-10 episode -> $(DEMO)/demo/mcts"
	$(PY) -m pipelines.demo planner=mcts $(NETS) out=$(DEMO)/demo/mcts
	@echo "== [3/6] MORE-10 on $(DEMO_CASES) generated hard cases"
	$(PY) -m pipelines.evaluate planner=more planner.budget=10 $(PRIOR) $(DEMO_EVAL) out=$(DEMO)/hard/more-10
	@echo "== [4/6] MCTS-10 on the same cases"
	$(PY) -m pipelines.evaluate planner=mcts planner.budget=10 $(DEMO_EVAL) out=$(DEMO)/hard/mcts-10
	@echo "== [5/6] the PPN alone on the same cases"
	$(PY) -m pipelines.evaluate planner=ppn $(PRIOR) $(DEMO_EVAL) out=$(DEMO)/hard/ppn-0
	@echo "== [6/6] the report"
	$(PY) -m reports.first $(DEMO)

# make repro: everything from nothing, set-up included: `dvc repro` of the default profile, clocked
# (reports/repro.py: each stage's time from the run's own log, the machine's speed before and after),
# -> reports/out/REPORT.md and reports/repro/REPORT.md; `make readme` splices both into the README.
REPRO := runs/repro
repro-clock:
	mkdir -p $(REPRO) && rm -f $(REPRO)/dvc.log && date +%s > $(REPRO)/start

repro: repro-clock $(CORE)
	$(PY) -m more.bench --only push_ms --only ppn_state_ms > $(REPRO)/speed-before.txt
	set -o pipefail; $(VENV)/bin/dvc repro 2>&1 | $(PY) -m reports.repro clock $(REPRO)/dvc.log
	$(PY) -m more.bench --only push_ms --only ppn_state_ms > $(REPRO)/speed-after.txt
	$(PY) tools/prune_lock.py dvc.lock
	$(PY) -m reports.repro report $(REPRO) reports/repro

# The shipped networks (models/) from the default profile's outputs; commit them with dvc.lock
# (tests/test_models.py checks that their digests are the lock's).
models:
	mkdir -p models/gpn models/ppn
	cp runs/train_gpn/model.pt runs/train_gpn/model.json models/gpn/
	cp runs/train_ppn/stage2/model.pt runs/train_ppn/stage2/model.json models/ppn/

prune-lock: $(CORE)
	$(PY) tools/prune_lock.py dvc.lock

# Another profile as a DVC run of the committed HEAD in a worktree of its own (runs/<profile>-profile),
# sharing this project's DVC cache. It starts from this workspace's outputs, which must be those of
# HEAD's dvc.lock (`make repro` first; checked), so DVC reruns only the stages whose parameters the
# profile changes, and what depends on them. The report lands in reports/<profile>; the workspace
# here is left as it is.
#   make full:  5 trials per case everywhere (hours on a 2-core CPU)
#   make claim: the ten main evaluations at 5 trials (17-23 min here): the paper's claim (issue 17)
#   PROFILE_ARGS: more overrides of the profile, e.g. make claim PROFILE_ARGS=evaluate.workers=2 (two
#   trials at a time: about half the wall time; each trial's time then shares the 2 cores)
define profile_run
	@test "$$($(VENV)/bin/dvc status --json)" = "{}" \
		|| { echo "this workspace is not what dvc.lock says: run make repro (and commit) first"; exit 1; }
	rm -rf runs/$(1)-profile && git worktree prune
	git worktree add --detach runs/$(1)-profile HEAD
	mkdir -p runs/$(1)-profile/runs
	for d in runs/*; do case $$d in runs/*-profile) ;; *) cp -a $$d runs/$(1)-profile/runs/;; esac; done
	cd runs/$(1)-profile && $(abspath $(VENV))/bin/dvc cache dir --local $(abspath .dvc/cache) \
		&& $(abspath $(PY)) -m pipelines.params profile=$(1) $(PROFILE_ARGS) && $(abspath $(VENV))/bin/dvc repro
	rm -rf reports/$(1) && cp -r runs/$(1)-profile/reports/out reports/$(1)
	cp runs/$(1)-profile/dvc.lock reports/$(1)/pipeline.lock  # what it ran: tests/test_readme.py checks it is current
endef

full: $(CORE)
	$(call profile_run,full)

claim: $(CORE)
	$(call profile_run,claim)

# Generalisation to the paper's own arrangements (../shared/paper-cases/train, never trained on):
# MORE-10 and the PPN alone with the pipeline's networks and the report's settings (about 10 min)
PAPER_RUNS := runs/manual/paper_train
paper-check: $(CORE)
	$(PY) -m pipelines.evaluate planner=more planner.budget=10 cases=paper_train trials=1 record=none resume=false \
		out=$(PAPER_RUNS)/more-10
	$(PY) -m pipelines.evaluate planner=ppn cases=paper_train trials=1 record=none resume=false out=$(PAPER_RUNS)/ppn-0
	$(PY) -m reports.paper_check $(PAPER_RUNS) reports/paper_train

# Table IV on all 22 novel hard cases (the default profile plays 3): MORE-10, MCTS-10 and the PPN
# through the simulated reality under each perception, the pipeline's networks; then the suite's
# hardness: MCTS-50 on it in simulation, HARDNESS_TRIALS per case, against MCTS-50 on the hard suite
# at as many (HARD_MCTS50: `make claim`'s 22 x 5; run it first). About 50 min for the nine robot-stage
# runs and the report (they took 39 min at push_ms 31 ms), the library ones slowest, and about 60 min
# for the five MCTS-50 trials (58 min at push_ms 33-34 ms)
NOVEL_RUNS := runs/manual/novel
NOVEL_PLANNERS ?= more-10 mcts-10 ppn-0
HARDNESS_TRIALS ?= 5
HARD_MCTS50 ?= runs/claim-profile/runs/evaluate/hard/mcts-50
novel-check: $(CORE)
	@test -f $(HARD_MCTS50)/episodes.csv || { echo "no $(HARD_MCTS50)/episodes.csv: run make claim first \
		(its MCTS-50 on the hard suite is the hardness reference), or pass HARD_MCTS50=<run folder>"; exit 1; }
	for p in truth reconstruct library; do for r in $(NOVEL_PLANNERS); do \
		$(PY) -m pipelines.real_eval planner=$${r%-*} planner.budget=$${r##*-} perception=$$p cases=novel_hard \
			limit=22 trials=1 record=none resume=false out=$(NOVEL_RUNS)/$$p/$$r || exit 1; done; done
	$(PY) -m pipelines.evaluate planner=mcts planner.budget=50 cases=novel_hard trials=$(HARDNESS_TRIALS) \
		record=none resume=false out=$(NOVEL_RUNS)/hardness/mcts-50
	$(PY) -m reports.novel_check $(NOVEL_RUNS) reports/novel_check $(HARD_MCTS50)

# Issue 28's PPN study: the pipeline's push network against one trained (both stages, the profile's
# epochs) on its data plus MCTS-300 episodes of 30 new edge-target arrangements (tools/edge_arrangements.py),
# each played with the report's settings; runs in runs/manual/ppn_edge, report in reports/ppn_edge
# (about 20 min here; `make paper-check` first for the pipeline's row on the paper's cases)
EDGE := runs/manual/ppn_edge
EDGE_DATA := data=[runs/push_data,$(EDGE)/push_data]
EDGE_EVAL := planner.prior.model_dir=$(EDGE)/stage2 trials=1 record=none resume=false
ppn-edge-study: $(CORE)
	$(PY) tools/edge_arrangements.py $(EDGE)/arrangements
	$(PY) -m pipelines.collect_push cases=dir cases.path=$(EDGE)/arrangements '~cases.n_cases' 'switches=[0]' \
		trials=2 workers=2 out=$(EDGE)/push_data
	$(PY) -m pipelines.train_ppn '$(EDGE_DATA)' out=$(EDGE)/stage1
	$(PY) -m pipelines.train_ppn train=ppn_stage2 '$(EDGE_DATA)' train.init=$(EDGE)/stage1/model.pt out=$(EDGE)/stage2
	for s in hard simple paper_train; do $(PY) -m pipelines.evaluate planner=ppn cases=$$s $(EDGE_EVAL) \
		out=$(EDGE)/eval/$$s/ppn-0 || exit 1; done
	$(PY) -m pipelines.evaluate planner=more planner.budget=10 cases=hard $(EDGE_EVAL) out=$(EDGE)/eval/hard/more-10
	$(PY) -m reports.ppn_edge $(EDGE) reports/ppn_edge

# Two pytest workers, one per core (tests/conftest.py: the tiny pipeline's chain on one, the rest of the
# suite beside it), each test one torch thread so that the two never oversubscribe the cores
PYTEST := OMP_NUM_THREADS=1 $(PY) -m pytest -n 2 --dist loadgroup -q
test: setup
	$(PYTEST) -m "not slow"

test-all: setup
	$(PYTEST)

bench: $(CORE)
	$(PY) -m more.bench

lint: setup
	$(VENV)/bin/ruff check .

# Recordings: `make view` opens make demo's MORE episode; `make view RRD=<file.rrd ...>` (desktop viewer) or `make view-web RRD=...`
# (web viewer on 127.0.0.1; on a remote box: ssh -N -L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876 <host>).
# `make view RRD=` starts an empty viewer that shows `record=live` runs as they search.
RRD ?= $(DEMO)/demo/more/episode-000.rrd
view: $(CORE)
	$(PY) -m more.viz.view $(RRD)

view-web: $(CORE)
	$(PY) -m more.viz.view --web --web-port $(WEB_PORT) --grpc-port $(GRPC_PORT) $(RRD)

# The README's screenshot of a MORE search (headless chromium + playwright): docs/screenshot.png
screenshot: setup
	$(PY) -m reports.screenshot $(RRD) docs/screenshot.png

# The README's result tables from the report `dvc repro` wrote (reports/readme.py)
readme: $(CORE)
	$(PY) -m reports.readme

# Record the tested set after changing pyproject.toml's ranges (and running the tests)
constraints: setup
	{ sed -n '1,4p' constraints.txt; $(PY) -m pip freeze --exclude-editable \
		| sed -E 's/^(torch==[0-9.]+)\+[a-z0-9]+$$/\1/'; } > constraints.txt.new && mv constraints.txt.new constraints.txt

clean:
	rm -rf $(VENV) runs .pytest_cache
