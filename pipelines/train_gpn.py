"""Train the grasp network: ``python -m pipelines.train_gpn [model=gpn_fast] [train.epochs=30]``.

The epochs are the profile's (``conf/train_gpn.yaml``); the output ``runs/manual/train_gpn`` (the
train_gpn stage writes ``runs/train_gpn``).

Resumes from ``<out>/checkpoint.pt`` when present; writes model.pt, model.json, metrics.json/csv.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from more.learning.gpn.train import TrainConfig, train
from pipelines.compose import metrics_line, train_config

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="train_gpn", version_base="1.3")
def main(cfg: DictConfig) -> None:
    log.info("%s -> %s", metrics_line(train(cfg.data, cfg.out, train_config(TrainConfig, cfg))), cfg.out)


if __name__ == "__main__":
    main()
