"""Held-out evaluation of grasp evaluators in simulation: ``python -m more.grasp.evaluate``.

On scenes the training never saw (dropped with another seed), each of a few objects in turn is the
target; every evaluator's top grasp is executed from the same snapshot. Reported per evaluator:
success of the executed top grasp, precision of the grasps it scores above 0.8 (those the episode
would execute) and their count, and the AUC of the score against the outcome.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from more.grasp.analytic import AnalyticGrasp
from more.grasp.base import GraspEvaluator
from more.grasp.data import CollectConfig, drop_scene
from more.grasp.train import auc
from more.sim.observation import Observation
from more.sim.world import World


def trial_grasps(evaluators: dict[str, GraspEvaluator], scenes: int, seed: int, targets: int = 3,
                 world: World | None = None, progress: bool = True) -> pd.DataFrame:
    """One row per (evaluator, scene, target): score of the top grasp and whether it succeeded."""
    rows = []
    own = world is None
    world = world or World()
    try:
        for s in tqdm(range(scenes), desc="held-out scenes", disable=not progress, dynamic_ncols=True):
            world.load(drop_scene(s, seed, CollectConfig()))
            snap, obs = world.snapshot(), world.observe()
            on_table = [k for k in range(world.n_objects) if (obs.seg == k + 1).any()]
            for t in on_table[:targets]:
                view = Observation(obs.color, obs.height, obs.seg, target_label=t + 1)
                for name, ev in evaluators.items():
                    est = ev.evaluate(view)
                    world.restore(snap)
                    world.target_index = t
                    ok = world.grasp(est.world_xy(world.workspace), est.angle, est.surface_z(view)).success
                    rows.append({"evaluator": name, "scene": s, "target": t, "score": est.score, "success": int(ok)})
        world.restore(snap)
    finally:
        if own:
            world.close()
    return pd.DataFrame(rows)


def summarise(trials: pd.DataFrame, threshold: float = 0.8) -> pd.DataFrame:
    out = []
    for name, g in trials.groupby("evaluator", sort=False):
        above = g[g["score"] > threshold]
        out.append({"evaluator": name, "grasps": len(g), "top_success": g["success"].mean(),
                    "above_08": len(above), "precision_08": above["success"].mean() if len(above) else np.nan,
                    "auc": auc(g["score"].to_numpy(), g["success"].to_numpy())})
    return pd.DataFrame(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m more.grasp.evaluate", description=__doc__.splitlines()[0])
    ap.add_argument("--model-dir", default="runs/train_gpn", help="train_gpn output folder")
    ap.add_argument("--scenes", type=int, default=60)
    ap.add_argument("--seed", type=int, default=1000, help="scene seed (training uses 0)")
    ap.add_argument("--targets", type=int, default=3, help="targets per scene")
    ap.add_argument("--out", default="runs/gpn_eval")
    args = ap.parse_args(argv)
    from more.grasp.gpn import GPNGrasp  # noqa: PLC0415  (torch only when a network is evaluated)

    evaluators: dict[str, GraspEvaluator] = {"analytic": AnalyticGrasp()}
    if Path(args.model_dir, "model.pt").is_file():
        for mode in ("none", "reference", "stable"):
            evaluators[f"gpn_{mode}"] = GPNGrasp(args.model_dir, post_checks=mode)
    trials = trial_grasps(evaluators, args.scenes, args.seed, args.targets)
    table = summarise(trials)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    trials.to_csv(out / "grasps.csv", index=False)
    table.to_csv(out / "summary.csv", index=False)
    (out / "metrics.json").write_text(json.dumps(
        {r["evaluator"]: {k: (None if isinstance(v, float) and np.isnan(v) else v) for k, v in r.items()
                          if k != "evaluator"} for r in table.to_dict("records")}, indent=2) + "\n")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
