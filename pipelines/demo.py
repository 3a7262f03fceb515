"""The demo: one recorded MCTS episode on the first generated adversarial case (or ``case=<file>``).

    python -m pipelines.demo [seed=0] [planner.budget=10] [case=path/to/case.txt] [out=runs/manual/demo/mcts]
    python -m pipelines.demo record=live      # and watch it in a viewer started first: make view

Defaults are the profile's (``conf/demo.yaml``); the demo@<planner> stages write ``runs/demo/<planner>``.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from more.evaluation.episode import Trial, run_episode
from more.infra.atomic import write_json
from more.viz import NullRecorder, Recorder
from more.viz.view import live_url
from more.world import AnalyticGrasp, cases
from more.world.suites import generated_suite
from more.world.world import World
from pipelines.play import trial_setup

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="demo", version_base="1.3")
def main(cfg: DictConfig) -> None:
    setup = trial_setup(cfg)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    with World(setup.sim) as execution, World(setup.sim) as planning:
        # the suite's adversarial filter is the analytic one whatever the evaluator under test
        case = (cases.load(cfg.case) if cfg.case
                else generated_suite(cfg.seed, 1, "adversarial", execution, AnalyticGrasp())[0])
        cases.save(case, out / f"{case.name}.txt")
        live = (cfg.viewer or live_url()) if str(cfg.record) == "live" else None
        with Recorder(out / "episode-000.rrd", live=live) if cfg.record else NullRecorder() as recorder:
            ep = run_episode(setup, Trial(case, 0, int(cfg.seed)), execution, planning, recorder)
    write_json(out / "result.json", ep.row())
    log.info("%s: completed=%s actions=%d (%s) in %.1f s -> %s", ep.case, ep.completed, ep.num_actions, ep.reason,
             ep.total_s, out)


if __name__ == "__main__":
    main()
