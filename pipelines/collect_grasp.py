"""Collect self-supervised grasp data: ``python -m pipelines.collect_grasp scenes=80 [out=runs/manual/grasp_data]``.

Resumable: complete scene shards are kept, the rest regenerated from the same seeds.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from more.learning.gpn.data import collect, per_object
from more.world.world import World

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="collect_grasp", version_base="1.3")
def main(cfg: DictConfig) -> None:
    model = None
    if cfg.model_dir:  # explore with the current network as well (collect.model = its share)
        from more.learning.gpn.evaluator import GPNGrasp  # noqa: PLC0415  (torch only when a network is used)

        model = per_object(GPNGrasp(cfg.model_dir, post_checks="stable"))
    with World(instantiate(cfg.sim)) as world:
        manifest = collect(cfg.out, int(cfg.scenes), int(cfg.seed), instantiate(cfg.collect), world, model,
                           workers=int(cfg.workers))
    log.info("%d scenes, %d grasps (%d successes), %d labels -> %s", manifest["scenes"], manifest["executed"],
             manifest["successes"], manifest["labels"], cfg.out)


if __name__ == "__main__":
    main()
