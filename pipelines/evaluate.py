"""Evaluate a planner on a case suite (docs/DESIGN.md §4 contract).

    python -m pipelines.evaluate planner=more planner.budget=10 cases=hard   # the report's MORE-10 row, by hand
    python -m pipelines.evaluate planner=mcts planner.budget=10 cases=dir cases.path=<folder> \
        trials=5 seed=0 out=<dir> [record=first|all|none|live] [limit=N]
    python -m pipelines.evaluate planner=more cases=simple      # cases=hard (default) | simple | dir
    python -m pipelines.evaluate profile=tiny planner=more      # another profile's settings (conf/profile/)
    python -m pipelines.evaluate -m planner.budget=10,20,50      # one output folder per budget
    python -m pipelines.evaluate workers=2 [executor=ray] [ray=cluster]   # trials in parallel (times not comparable)
    python -m pipelines.evaluate planner=mcts planner.workers=2      # each search in parallel (2 planning processes)
    python -m pipelines.evaluate -m hydra/launcher=joblib hydra.launcher.n_jobs=2 planner=mcts,more  # jobs in parallel

Defaults are the profile's (``conf/evaluate.yaml``): a run without overrides but its planner, budget and
suite plays the pipeline's row of them, into ``runs/manual/evaluate/<suite>/<planner>-<N>`` (the
evaluate_* stages write ``runs/evaluate/``, DVC's outputs).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from more.evaluation.trials import evaluate
from pipelines.play import fanout, summary_line, trial_run

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    cases, setup, plan, run_log = trial_run(cfg)
    try:
        episodes = evaluate(cases, setup, plan, run_log, fanout(cfg), cfg.viewer)
    finally:
        if hasattr(setup.planner, "close"):  # planner.workers > 1: its planning processes
            setup.planner.close()
    log.info(summary_line(cfg.out, episodes))


if __name__ == "__main__":
    main()
