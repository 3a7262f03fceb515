"""Train the grasp network: ``python -m pipelines.train_gpn [model=gpn_fast] [train.epochs=30]``.

Resumes from ``<out>/checkpoint.pt`` when present; writes model.pt, model.json, metrics.json/csv.
"""

from __future__ import annotations

from pathlib import Path

import hydra
from omegaconf import DictConfig, OmegaConf

from more.grasp.train import TrainConfig, train

CONF = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF, config_name="train_gpn", version_base="1.3")
def main(cfg: DictConfig) -> None:
    settings = OmegaConf.to_container(cfg.train, resolve=True)
    config = TrainConfig(model=cfg.model.name, model_kwargs=dict(cfg.model.kwargs), **settings)
    final = train(cfg.data, cfg.out, config)
    print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in final.items()))


if __name__ == "__main__":
    main()
