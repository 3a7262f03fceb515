"""The robot stage (docs/DESIGN.md §4 contract, issue 7): a planner on a case suite through a robot.

    python -m pipelines.real_eval planner=more planner.budget=10 [robot=sim_real] [limit=6] \
        trials=1 seed=0 out=<dir> [record=first|all|none] [robot/perturbation=none]
    python -m pipelines.real_eval planner=mcts planner.budget=10   # the report's robot-stage MCTS-10 row, by hand
    python -m pipelines.real_eval robot=ur5e robot.dry_run=false robot.host=<ip> robot.calibration=<file>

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

from more.evaluation.trials import RunLog, TrialPlan, record_mode
from more.robot.evaluation import evaluate_robot
from pipelines.compose import case_suite, run_stamp, trial_setup

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="real_eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    cases = case_suite(cfg.cases, int(cfg.limit))
    setup = trial_setup(cfg)
    robot = instantiate(cfg.robot, _convert_="all")
    plan = TrialPlan(int(cfg.trials), int(cfg.seed), record_mode(cfg.record))
    log = RunLog(Path(cfg.out), run_stamp(cfg, cases, extra=("robot", "perception")), bool(cfg.resume))
    try:
        episodes = evaluate_robot(cases, setup, robot, plan, log, instantiate(cfg.perception, _convert_="all"))
    finally:
        robot.close()
    summary = (Path(cfg.out) / "summary.csv").read_text()
    log.info("%d trials on %d cases -> %s\n%s", len(episodes), episodes["case"].nunique(), cfg.out, summary.rstrip())


if __name__ == "__main__":
    main()
