"""The lifelong rounds table: ``python -m pipelines.lifelong_rounds table.last=K [root=runs/manual/lifelong]``
writes ``${table.out}`` (``${root}/rounds.csv``; the lifelong_rounds stage: root=runs/lifelong): round 0
(collect_push's MCTS data, train_ppn, the main evaluation of MORE-N on the rounds' cases and trials) and
rounds 1..K (``more.evaluation.lifelong``)."""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from more.evaluation import lifelong
from more.infra.atomic import write_csv
from pipelines.lifelong import CONF, round_zero

log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="lifelong", version_base="1.3")
def main(cfg: DictConfig) -> None:
    folders = [Path(cfg.root) / f"round-{k}" for k in range(1, int(cfg.table.last) + 1)]
    table = lifelong.table(round_zero(cfg), folders, int(cfg.evaluate.trials))
    out = Path(cfg.table.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(out, table)
    log.info("%s:\n%s", out, table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
