"""Collect PPN training data with MCTS: ``python -m pipelines.collect_push [cases=paper_train] [workers=2]``.

    python -m pipelines.collect_push executor=ray workers=2              # a local Ray instance
    python -m pipelines.collect_push executor=ray ray=cluster workers=64 # a running Ray cluster

Resumable: complete shards are kept, the missing ones are played again from their seeds.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from more.evaluation.collect import Collection, collect, shard_specs
from pipelines.compose import case_suite, play_stamp
from pipelines.play import fanout, trial_setup

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="collect_push", version_base="1.3")
def main(cfg: DictConfig) -> None:
    specs = shard_specs(case_suite(cfg.cases), list(cfg.switches), int(cfg.trials), int(cfg.seed))
    # the stamp says how a shard is played: not which shards, where, nor on which workers or backend
    target = Collection(Path(cfg.out), int(cfg.seed), play_stamp(cfg, cfg.planner),
                        Path(cfg.stats) if cfg.stats else None)
    out = collect(target, specs, trial_setup(cfg), fanout(cfg))
    run = out["run"]
    log.info("%d shards, %d trees, %d transitions -> %s; this run: %d shards, %d transitions in %.0f s "
             "(%s per min, %d workers, %s)", out["shards"], out["decisions"], out["records"], cfg.out,
             run["shards"], run["records"], run["seconds"], run["transitions_per_min"], run["workers"],
             run["executor"])


if __name__ == "__main__":
    main()
