"""Write ``params.yaml``: ``conf/pipeline.yaml`` composed with Hydra, exactly as ``dvc exp run`` does
with DVC's Hydra composition on (``.dvc/config``), for users of plain ``dvc repro``::

    python -m pipelines.params                    # the default profile (the committed params.yaml)
    python -m pipelines.params profile=tiny evaluate.trials=2 && dvc repro
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from more.infra.atomic import write_text

ROOT = Path(__file__).resolve().parents[1]
log = logging.getLogger(__name__)


def compose_params(overrides: list[str] | None = None) -> str:
    """The YAML text of ``params.yaml`` for these Hydra overrides."""
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base=None):
        cfg = compose(config_name="pipeline", overrides=list(overrides or []))
    OmegaConf.resolve(cfg)
    return OmegaConf.to_yaml(cfg)


def main(argv: list[str]) -> None:
    logging.basicConfig(format="%(message)s", level=logging.INFO, stream=sys.stdout)  # a CLI: its line to stdout
    out = ROOT / "params.yaml"
    write_text(out, compose_params(argv))
    log.info("%s: %s", out.relative_to(ROOT), " ".join(argv) or "default profile")


if __name__ == "__main__":
    main(sys.argv[1:])
