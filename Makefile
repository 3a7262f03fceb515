# Two commands set everything up on a fresh machine: `make demo` and `make test`.
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# CPU wheel of torch: installed *before* the package, so that resolving the project's `torch==2.13.0`
# finds it satisfied instead of pulling a multi-GB CUDA build (see README, "GPU").
TORCH  ?= torch==2.13.0

export DVC_NO_ANALYTICS := 1
# dvc.yaml stages call `python`: make it the project's interpreter
export PATH := $(abspath $(VENV))/bin:$(PATH)
export PYTHONUNBUFFERED := 1

.PHONY: setup demo full test test-all bench lint clean

$(STAMP): pyproject.toml
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet "$(TORCH)"
	$(PY) -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

setup: $(STAMP)

demo: setup
	$(VENV)/bin/dvc repro

# The full profile (5 trials per case everywhere) as a DVC run of the committed HEAD in a worktree of
# its own, sharing this project's DVC cache (the stages it has in common with the default profile
# are restored, not rerun); its report replaces reports/full. The workspace here is left as it is.
FULL := runs/full-profile
full: setup
	rm -rf $(FULL) && git worktree prune
	git worktree add --detach $(FULL) HEAD
	cd $(FULL) && $(abspath $(VENV))/bin/dvc cache dir --local $(abspath .dvc/cache) \
		&& $(abspath $(PY)) -m pipelines.params profile=full && $(abspath $(VENV))/bin/dvc repro
	rm -rf reports/full && cp -r $(FULL)/reports/out reports/full

test: setup
	$(PY) -m pytest -m "not slow" -q

test-all: setup
	$(PY) -m pytest -q

bench: setup
	$(PY) -m more.bench

lint: setup
	$(VENV)/bin/ruff check more pipelines tests reports

clean:
	rm -rf $(VENV) runs .pytest_cache
