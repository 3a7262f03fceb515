"""The ablation table: ``python -m pipelines.ablate [main_runs=runs/evaluate/hard] [out=runs/manual/ablation.csv]``.

Reads the evaluation runs (never reruns them) and writes one row per method x training data x depth
x budget (``more.evaluation.results.ablation_table``); DVC plots it (the ablate stage: ``out=runs/ablation.csv``).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
from omegaconf import DictConfig

from more.evaluation.results import ablation_table
from more.infra.atomic import write_csv

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


@hydra.main(config_path=CONF, config_name="ablate", version_base="1.3")
def main(cfg: DictConfig) -> None:
    table = ablation_table(cfg.main_runs, cfg.ablate_runs, cfg.ppn,
                           (str(cfg.grasp.execution), str(cfg.grasp.planning)))
    if table.empty:
        raise SystemExit(f"no evaluation runs under {cfg.main_runs} or {cfg.ablate_runs}")
    out = Path(cfg.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    write_csv(out, table)
    log.info("%s: %d rows\n%s", out, len(table), table.to_string(index=False))


if __name__ == "__main__":
    main()
