"""Evaluation results on disk, as the report and the ablation read them.

Layout (written by ``pipelines.evaluate`` through dvc.yaml): ``<root>/<suite>/<planner>-<budget>/``
holding ``episodes.csv`` and ``summary.csv`` (docs/DESIGN.md §4); the ablation's runs live under
``runs/ablate/data-<fraction>/more-<budget>/`` and ``runs/ablate/depth-<d>/more-<budget>/``.
Tables are always recomputed from ``episodes.csv`` with ``more.evaluation.metrics``, never copied.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from more.evaluation.metrics import per_case, summarise


@dataclass(frozen=True)
class RunDir:
    """One evaluated (planner, budget) folder. label: ``MORE-50``, ``MCTS-10``, ``PPN``."""

    folder: Path
    planner: str
    budget: int

    @property
    def label(self) -> str:
        return "PPN" if self.planner == "ppn" else f"{self.planner.upper()}-{self.budget}"

    def episodes(self) -> pd.DataFrame:
        return pd.read_csv(self.folder / "episodes.csv")

    def summary(self) -> pd.Series:
        return summarise(self.episodes()).iloc[0]


def parse_run(folder: Path) -> RunDir | None:
    """A ``<planner>-<budget>`` folder with an ``episodes.csv``; None for anything else."""
    planner, _, budget = folder.name.rpartition("-")
    if not planner or not budget.isdigit() or not (folder / "episodes.csv").is_file():
        return None
    return RunDir(folder, planner, int(budget))


def find_runs(suite_dir: str | Path) -> list[RunDir]:
    """Every run of one suite folder, sorted by planner then budget."""
    root = Path(suite_dir)
    runs = [r for p in sorted(root.iterdir()) if p.is_dir() and (r := parse_run(p))] if root.is_dir() else []
    return sorted(runs, key=lambda r: (r.planner, r.budget))


def pick(runs: list[RunDir], planner: str, budget: int | None = None) -> RunDir | None:
    """The run of ``planner`` at ``budget`` (None: its largest budget)."""
    mine = [r for r in runs if r.planner == planner]
    if budget is not None:
        mine = [r for r in mine if r.budget == budget]
    return max(mine, key=lambda r: r.budget, default=None)


def paired_difference(a: RunDir, b: RunDir) -> tuple[float, float, int]:
    """Mean and standard error over the cases both solved of (a's actions - b's actions), and how
    many cases that is: the noise measure behind "no more actions than, within noise"."""
    pa, pb = per_case(a.episodes())["actions"], per_case(b.episodes())["actions"]
    d = (pa - pb).dropna()
    if d.empty:
        return math.nan, math.nan, 0
    se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.nan
    return float(d.mean()), se, len(d)


def ablation_table(evaluate_dir: str | Path, ablate_dir: str | Path, train_dir: str | Path) -> pd.DataFrame:
    """One row per (method, training data, depth, budget) of the ablation: MCTS and MORE of the main
    evaluation (``evaluate_dir``, one suite) next to MORE with PPNs trained on data fractions and
    MORE at other depths (``ablate_dir``). ``train_records`` counts the PPN's training records."""
    main = find_runs(evaluate_dir)
    full = _train_records(Path(train_dir))
    rows = []
    for run in main:
        if run.planner == "mcts":
            rows.append(_row(run, "MCTS", math.nan, math.nan, 4))
        elif run.planner == "more":
            rows.append(_row(run, "MORE", 1.0, full, 2))
    root = Path(ablate_dir)
    for sub in sorted(root.glob("data-*")) if root.is_dir() else []:
        fraction = float(sub.name.removeprefix("data-"))
        records = _train_records(sub / "stage2")
        rows += [_row(r, "MORE", fraction, records, 2) for r in find_runs(sub) if r.planner == "more"]
    for sub in sorted(root.glob("depth-*")) if root.is_dir() else []:
        depth = int(sub.name.removeprefix("depth-"))
        rows += [_row(r, "MORE", 1.0, full, depth) for r in find_runs(sub) if r.planner == "more"]
    cols = ["method", "data_fraction", "train_records", "depth", "budget", "actions_per_case", "time_s",
            "completion", "grasp_success", "cases", "trials", "cases_unsolved"]
    table = pd.DataFrame(rows, columns=cols)
    return table.sort_values(["method", "depth", "data_fraction", "budget"], na_position="first").reset_index(drop=True)


def _row(run: RunDir, method: str, fraction: float, records: float, depth: int) -> dict:
    s = run.summary()
    return dict(method=method, data_fraction=fraction, train_records=records, depth=depth, budget=run.budget,
                actions_per_case=s["actions_per_case"], time_s=s["time_s"], completion=s["completion"],
                grasp_success=s["grasp_success"], cases=int(s["cases"]), trials=int(s["trials"]),
                cases_unsolved=int(s["cases_unsolved"]))


def _train_records(folder: Path) -> float:
    path = folder / "metrics.json"
    return float(json.loads(path.read_text()).get("train_records", np.nan)) if path.is_file() else math.nan
