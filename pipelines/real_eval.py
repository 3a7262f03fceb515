"""The robot stage (docs/DESIGN.md §4 contract, issue 7): a planner on a case suite through a robot.

    python -m pipelines.real_eval planner=more planner.budget=10 [robot=sim_real] [limit=6] \
        trials=1 seed=0 out=<dir> [record=first|all|none] [robot/perturbation=none]
    python -m pipelines.real_eval planner=mcts planner.budget=10   # the report's robot-stage MCTS-10 row, by hand
    python -m pipelines.real_eval robot=ur5e robot.dry_run=false robot.host=<ip> robot.calibration=<file>
    python -m pipelines.real_eval perception=reconstruct cases=novel_hard limit=3   # a Table IV row, by hand

Writes episodes.csv and summary.csv (as pipelines.evaluate; plan_s holds planning only),
perception.csv and perception.json (pose errors against the hidden truth, sim_real only). Defaults
are the profile's (``conf/real_eval.yaml``), the output ``runs/manual/real_eval/<suite>/<planner>-<N>``
(the real_eval@* stages write ``runs/real_eval/``).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from more.robot.evaluation import evaluate_robot
from pipelines.play import summary_line, trial_run

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="real_eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    cases, setup, plan, run_log = trial_run(cfg, extra=("robot", "perception"))
    robot = instantiate(cfg.robot, _convert_="all")
    try:
        episodes = evaluate_robot(cases, setup, robot, plan, run_log, instantiate(cfg.perception, _convert_="all"))
    finally:
        robot.close()
    log.info(summary_line(cfg.out, episodes))


if __name__ == "__main__":
    main()
