"""Compare grasp evaluators on held-out scenes: ``python -m pipelines.gpn_eval [scenes=60] [gpn.model_dir=...]``.

Writes grasps.csv (one row per evaluator, scene and target), summary.csv and metrics.json (DVC metrics)
into ``runs/manual/gpn_eval`` (the gpn_eval stage: ``runs/gpn_eval``). Scenes and post-check modes are
the profile's (``conf/gpn_eval.yaml``; every mode: ``post_checks=[none,reference,stable]``).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from more.evaluation.gpn_eval import trial_grasps, write_comparison
from more.world.world import World

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="gpn_eval", version_base="1.3")
def main(cfg: DictConfig) -> None:
    evaluators = {"analytic": instantiate(cfg.analytic)}
    if Path(cfg.gpn.model_dir, "model.pt").is_file():
        evaluators |= {f"gpn_{mode}": instantiate(cfg.gpn, post_checks=mode) for mode in cfg.post_checks}
    with World(instantiate(cfg.sim)) as world:
        trials = trial_grasps(evaluators, int(cfg.scenes), int(cfg.seed), int(cfg.targets), world)
    table = write_comparison(trials, Path(cfg.out))
    log.info("%d scenes x %d targets -> %s\n%s", int(cfg.scenes), int(cfg.targets), cfg.out,
             table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))


if __name__ == "__main__":
    main()
