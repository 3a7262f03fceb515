"""Train the push network, one stage per run (``conf/train_ppn.yaml``)::

    python -m pipelines.train_ppn                          # stage 1 -> runs/manual/train_ppn/stage1
    python -m pipelines.train_ppn train=ppn_stage2         # stage 2 from the pipeline's stage 1 -> .../stage2
    python -m pipelines.train_ppn 'data=[runs/push_data,runs/lifelong/round-1/data]'  # a union of folders

The network and epochs are the profile's (``conf/train_ppn.yaml``); the train_ppn_stage{1,2} stages
write ``runs/train_ppn/``.

Resumes from ``<out>/checkpoint.pt`` when present; writes model.pt, model.json, metrics.json/csv.
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from more.learning.ppn.train import PPNTrainConfig, train
from pipelines.compose import metrics_line, train_config

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="train_ppn", version_base="1.3")
def main(cfg: DictConfig) -> None:
    data = list(cfg.data) if OmegaConf.is_list(cfg.data) else cfg.data
    log.info("%s -> %s", metrics_line(train(data, cfg.out, train_config(PPNTrainConfig, cfg))), cfg.out)


if __name__ == "__main__":
    main()
