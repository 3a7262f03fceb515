"""The demo: one recorded MCTS episode on the first generated adversarial case (or ``case=<file>``).

    python -m pipelines.demo [seed=0] [planner.budget=10] [case=path/to/case.txt] [out=runs/demo]
"""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from more import cases
from more.episode import EpisodeConfig, run_episode
from more.grasp import AnalyticGrasp, build_evaluators
from more.record import NullRecorder, Recorder
from more.scenes import generated_suite
from more.sim.world import World

CONF = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF, config_name="demo", version_base="1.3")
def main(cfg: DictConfig) -> None:
    sim, planner = instantiate(cfg.sim), instantiate(cfg.planner)
    grasp, planning_grasp = build_evaluators(cfg.grasp)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    with World(sim) as execution, World(sim) as planning:
        # the suite's adversarial filter is the analytic one whatever the evaluator under test
        case = (cases.load(cfg.case) if cfg.case
                else generated_suite(cfg.seed, 1, "adversarial", execution, AnalyticGrasp())[0])
        cases.save(case, out / f"{case.name}.txt")
        with Recorder(out / "episode-000.rrd") if cfg.record else NullRecorder() as recorder:
            ep = run_episode(case, 0, int(cfg.seed), planner, execution, planning, grasp,
                             EpisodeConfig(max_actions=int(cfg.max_actions)), recorder, planning_grasp)
    tmp = out / "result.json.tmp"
    tmp.write_text(json.dumps(ep.row(), indent=2) + "\n")
    tmp.replace(out / "result.json")
    print(f"{ep.case}: completed={ep.completed} actions={ep.num_actions} ({ep.reason}) in {ep.total_s:.1f} s -> {out}")


if __name__ == "__main__":
    main()
