"""Scripted demo episode on a generated adversarial case (or ``case=<file>``), recorded to rerun.

    python -m pipelines.demo [seed=0] [case=path/to/case.txt] [out=runs/demo] [record=true]
"""

from __future__ import annotations

import json
from pathlib import Path

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from more import cases
from more.demo import run_demo
from more.record import NullRecorder, Recorder
from more.scenes import generated_suite
from more.sim.world import World

CONF = str(Path(__file__).resolve().parents[1] / "conf")


@hydra.main(config_path=CONF, config_name="demo", version_base="1.3")
def main(cfg: DictConfig) -> None:
    sim = instantiate(cfg.sim)
    grasp = instantiate(cfg.grasp)
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    if cfg.case:
        case = cases.load(cfg.case)
    else:
        with World(sim) as world:
            case = generated_suite(cfg.seed, 1, "adversarial", world, grasp)[0]
    cases.save(case, out / f"{case.name}.txt")
    recorder = Recorder(out / "episode-000.rrd") if cfg.record else NullRecorder()
    with recorder:
        result = run_demo(case, grasp, sim, recorder, seed=cfg.seed, max_actions=cfg.max_actions,
                          candidates=cfg.candidates)
    tmp = out / "result.json.tmp"
    tmp.write_text(json.dumps(result.__dict__, indent=2) + "\n")
    tmp.replace(out / "result.json")
    print(f"{result.case}: success={result.success} actions={result.actions} ({result.reason}) "
          f"in {result.seconds:.1f} s -> {out}")


if __name__ == "__main__":
    main()
