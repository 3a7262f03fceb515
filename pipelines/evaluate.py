"""Evaluate a planner on a case suite (docs/DESIGN.md §4 contract).

    python -m pipelines.evaluate planner=mcts planner.budget=10 cases=dir cases.path=<folder> \
        trials=5 seed=0 out=<dir> [record=first|all|none] [limit=N]
    python -m pipelines.evaluate planner=more cases=simple      # cases=hard (default) | simple | dir
    python -m pipelines.evaluate -m planner.budget=10,20,50      # one output folder per budget
    python -m pipelines.evaluate workers=2 [executor=ray] [ray=cluster]   # trials in parallel (times not comparable)
    python -m pipelines.evaluate planner=mcts planner.workers=2      # each search in parallel (2 planning processes)
    python -m pipelines.evaluate -m hydra/launcher=joblib hydra.launcher.n_jobs=2 planner=mcts,more  # jobs in parallel
"""

from __future__ import annotations

from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from more.evaluation.trials import evaluate, record_mode
from pipelines.compose import case_suite, grasp_evaluators, run_stamp

CONF = str(Path(__file__).resolve().parents[1] / "conf")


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
                            resume=bool(cfg.resume))
    finally:
        if hasattr(planner, "close"):  # planner.workers > 1: its planning processes
            planner.close()
    summary = (Path(cfg.out) / "summary.csv").read_text()
    print(f"{len(episodes)} trials on {episodes['case'].nunique()} cases -> {cfg.out}\n{summary}", end="")


if __name__ == "__main__":
    main()
