"""Held-out evaluation of grasp evaluators in simulation (``python -m pipelines.gpn_eval``).

On scenes the training never saw (dropped with another seed), each of a few objects in turn is the
target; every evaluator's top grasp is executed from the same snapshot. Reported per evaluator:
success of the executed top grasp, precision of the grasps it scores above 0.8 (those the episode
would execute) and their count, and the AUC of the score against the outcome.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from tqdm import tqdm

from more.infra.atomic import write_csv, write_json
from more.learning.gpn.data import CollectConfig, drop_scene
from more.learning.gpn.train import auc
from more.world.grasp import GraspEvaluator
from more.world.observation import Observation
from more.world.world import World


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


def write_comparison(trials: pd.DataFrame, out: Path) -> pd.DataFrame:
    """``summarise`` of ``trial_grasps``' table; writes ``grasps.csv``, ``summary.csv`` and
    ``metrics.json`` (per evaluator, DVC metrics) into ``out`` and returns the summary."""
    table = summarise(trials)
    out.mkdir(parents=True, exist_ok=True)
    write_csv(out / "grasps.csv", trials)
    write_csv(out / "summary.csv", table)
    write_json(out / "metrics.json", {r.pop("evaluator"): r for r in table.to_dict("records")})
    return table
