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
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from more.evaluation.trials import evaluate, record_mode
from pipelines.compose import case_suite, grasp_evaluators, run_stamp

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="evaluate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    cases = case_suite(cfg.cases, int(cfg.limit))
    grasp, planning_grasp = grasp_evaluators(cfg.grasp)
    planner = instantiate(cfg.planner)
    try:
        episodes = evaluate(cases, planner, instantiate(cfg.sim), grasp,
                            trials=int(cfg.trials), seed=int(cfg.seed), out=Path(cfg.out),
                            record=record_mode(cfg.record),
                            episode=instantiate(cfg.episode),
                            planning_grasp=planning_grasp, workers=int(cfg.workers), executor=str(cfg.executor),
                            ray=OmegaConf.to_container(cfg.ray, resolve=True), stamp=run_stamp(cfg, cases),
                            resume=bool(cfg.resume), viewer=cfg.viewer)
    finally:
        if hasattr(planner, "close"):  # planner.workers > 1: its planning processes
            planner.close()
    summary = (Path(cfg.out) / "summary.csv").read_text()
    log.info("%d trials on %d cases -> %s\n%s", len(episodes), episodes["case"].nunique(), cfg.out, summary.rstrip())


if __name__ == "__main__":
    main()
