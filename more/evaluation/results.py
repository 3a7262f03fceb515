"""Evaluation results on disk, as the report and the ablation read them.

Layout (written by ``pipelines.evaluate`` through dvc.yaml): ``<root>/<suite>/<planner>-<budget>/``
holding ``episodes.csv`` and ``summary.csv`` (docs/DESIGN.md §4); the ablation's runs live under
``runs/ablate/data-<fraction>/more-<budget>/``, ``runs/ablate/depth-<d>/more-<budget>/`` and
``runs/ablate/grasp-<execution>-<planning>/<suite>/<planner>-<budget>/`` (the grasp evaluators).
Tables are always recomputed from ``episodes.csv`` with ``more.evaluation.metrics``, never copied.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from more.evaluation.metrics import ACTION_CAP, counted_actions, per_case, summarise, unsolved_cases
from more.infra.resume import read_header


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

    def action_cap(self) -> int:
        """The episode's ``max_actions`` this run played under, from its resume log's settings
        (``episodes.jsonl``, ``more.infra.resume``); ``ACTION_CAP`` when the log is not there."""
        log = self.folder / "episodes.jsonl"
        head = read_header(log) if log.is_file() else None
        episode = (head or {}).get("settings", {}).get("config", {}).get("episode") or {}
        return int(episode.get("max_actions", ACTION_CAP))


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


@dataclass(frozen=True)
class Paired:
    """Run ``a`` against run ``b`` case by case, every case counted (``counted_actions``).

    mean, se, n: mean and standard error of (a's counted actions - b's) over the n cases both played
    (se NaN for one case); actions_a / actions_b: each run's counted actions per case; completion_a /
    completion_b: each run's completion (mean over cases of successful trials / trials);
    unsolved_a / unsolved_b: the cases where a trial of that run was unsolved; cap: the action cap
    charged per unsolved trial."""

    a: str
    b: str
    mean: float
    se: float
    n: int
    actions_a: float
    actions_b: float
    completion_a: float
    completion_b: float
    unsolved_a: tuple[str, ...]
    unsolved_b: tuple[str, ...]
    cap: int

    def no_more_actions(self, se_factor: float = 0.0) -> bool:
        """Whether "a needs no more actions than b": the mean difference at most ``se_factor`` standard errors
        (0 with one case, where there is no error to allow) and a's completion at least b's, so that a
        run cannot pass by failing cases."""
        margin = 0.0 if math.isnan(self.se) else se_factor * self.se
        # completions are means of per-case fractions summed in different orders: allow rounding
        return bool(self.mean <= margin and self.completion_a >= self.completion_b - 1e-12)

    def __iter__(self) -> Iterator[float]:
        """``mean, se, n = paired_difference(...)``: the triple the function returned before."""
        return iter((self.mean, self.se, self.n))


def paired_difference(a: RunDir, b: RunDir, cap: int | None = None) -> Paired:
    """``a`` against ``b`` over every case both played, unsolved trials counted by the rule of
    ``counted_actions`` with action cap ``cap`` (None: the cap the runs played under,
    ``RunDir.action_cap``): the noise measure behind "no more actions than, within noise".
    Raises ``ValueError`` when the two runs played other cases, or under other caps with ``cap`` None:
    their actions are not comparable then."""
    ea, eb = a.episodes(), b.episodes()
    only_a, only_b = set(ea["case"]) - set(eb["case"]), set(eb["case"]) - set(ea["case"])
    if only_a or only_b:
        raise ValueError(f"{a.label} ({a.folder}) and {b.label} ({b.folder}) played other cases: only "
                         f"{a.label}: {sorted(only_a)}, only {b.label}: {sorted(only_b)}")
    if cap is None:
        cap, other = a.action_cap(), b.action_cap()
        if cap != other:
            raise ValueError(f"{a.label} ({a.folder}) played with an action cap of {cap}, {b.label} ({b.folder}) "
                             f"with {other}: pass the cap to count unsolved trials with")
    ca, cb = counted_actions(ea, cap), counted_actions(eb, cap)
    d = ca - cb  # same case index on both sides
    se = float(d.std(ddof=1) / math.sqrt(len(d))) if len(d) > 1 else math.nan
    return Paired(a.label, b.label, float(d.mean()) if len(d) else math.nan, se, len(d),
                  float(ca.mean()), float(cb.mean()), float(per_case(ea)["completion"].mean()),
                  float(per_case(eb)["completion"].mean()), tuple(unsolved_cases(ea)), tuple(unsolved_cases(eb)),
                  int(cap))


def ablation_table(evaluate_dir: str | Path, ablate_dir: str | Path, train_dir: str | Path,
                   grasp: tuple[str, str] = ("analytic", "analytic")) -> pd.DataFrame:
    """One row per (method, training data, depth, grasp evaluators, budget) of the ablation: MCTS and
    MORE of the main evaluation (``evaluate_dir``, one suite, run with the ``grasp`` (execution,
    planning) evaluators) next to MORE with PPNs trained on data fractions, MORE at other depths and
    both planners under other grasp evaluators (``ablate_dir``). ``train_records`` counts the PPN's
    training records."""
    main = find_runs(evaluate_dir)
    full = _train_records(Path(train_dir))
    rows = []
    for run in main:
        if run.planner == "mcts":
            rows.append(_row(run, "MCTS", math.nan, math.nan, 4, grasp))
        elif run.planner == "more":
            rows.append(_row(run, "MORE", 1.0, full, 2, grasp))
    root = Path(ablate_dir)
    for sub in sorted(root.glob("data-*")) if root.is_dir() else []:
        fraction = float(sub.name.removeprefix("data-"))
        records = _train_records(sub / "stage2")
        rows += [_row(r, "MORE", fraction, records, 2, grasp) for r in find_runs(sub) if r.planner == "more"]
    for sub in sorted(root.glob("depth-*")) if root.is_dir() else []:
        depth = int(sub.name.removeprefix("depth-"))
        rows += [_row(r, "MORE", 1.0, full, depth, grasp) for r in find_runs(sub) if r.planner == "more"]
    for sub in sorted(root.glob("grasp-*")) if root.is_dir() else []:
        combo = tuple(sub.name.removeprefix("grasp-").split("-", 1))
        for r in find_runs(sub / Path(evaluate_dir).name):
            mcts = r.planner == "mcts"
            rows.append(_row(r, "MCTS" if mcts else "MORE", math.nan if mcts else 1.0, math.nan if mcts else full,
                             4 if mcts else 2, combo))
    cols = ["method", "data_fraction", "train_records", "depth", "execution_grasp", "planning_grasp", "budget",
            "actions_per_case", "time_s", "completion", "grasp_success", "cases", "trials", "cases_unsolved"]
    table = pd.DataFrame(rows, columns=cols)
    return table.sort_values(["method", "depth", "data_fraction", "execution_grasp", "planning_grasp", "budget"],
                             na_position="first").reset_index(drop=True)


def grasp_table(evaluate_root: str | Path, ablate_dir: str | Path, grasp: tuple[str, str], budget: int) -> pd.DataFrame:
    """The grasp evaluators as a factor over every suite: per (suite, planner, execution, planning),
    MCTS-``budget`` and MORE-``budget`` of the main evaluation (under ``grasp``) and of the grasp
    ablation, with their actions, time, completion and grasp success."""
    rows = []
    for suite in sorted(p for p in Path(evaluate_root).iterdir() if p.is_dir()) if Path(evaluate_root).is_dir() else []:
        runs = [(grasp, r) for r in find_runs(suite)]
        for sub in sorted(Path(ablate_dir).glob("grasp-*")):
            runs += [(tuple(sub.name.removeprefix("grasp-").split("-", 1)), r) for r in find_runs(sub / suite.name)]
        for (execution, planning), r in runs:
            if r.planner in ("mcts", "more") and r.budget == budget:
                s = r.summary()
                rows.append(dict(suite=suite.name, planner=r.label, execution_grasp=execution, planning_grasp=planning,
                                 actions_per_case=s["actions_per_case"], time_s=s["time_s"], completion=s["completion"],
                                 grasp_success=s["grasp_success"], cases=int(s["cases"]), trials=int(s["trials"])))
    cols = ["suite", "planner", "execution_grasp", "planning_grasp", "actions_per_case", "time_s", "completion",
            "grasp_success", "cases", "trials"]
    return pd.DataFrame(rows, columns=cols).sort_values(["suite", "planner", "execution_grasp", "planning_grasp"],
                                                        ignore_index=True)


def best_grasp(table: pd.DataFrame, completion: float = 0.95) -> tuple[str, str] | None:
    """The (execution, planning) evaluators with the fewest actions per case summed over every suite
    and planner of ``grasp_table``, among those completing at least ``completion`` everywhere."""
    if table.empty:
        return None
    combos = table.groupby(["execution_grasp", "planning_grasp"])
    ok = combos.filter(lambda g: (g["completion"] >= completion).all() and len(g) == combos.size().max())
    if ok.empty:
        return None
    totals = ok.groupby(["execution_grasp", "planning_grasp"])["actions_per_case"].sum()
    return tuple(totals.idxmin())


def _row(run: RunDir, method: str, fraction: float, records: float, depth: int, grasp: tuple[str, str]) -> dict:
    s = run.summary()
    return dict(method=method, data_fraction=fraction, train_records=records, depth=depth, execution_grasp=grasp[0],
                planning_grasp=grasp[1], budget=run.budget,
                actions_per_case=s["actions_per_case"], time_s=s["time_s"], completion=s["completion"],
                grasp_success=s["grasp_success"], cases=int(s["cases"]), trials=int(s["trials"]),
                cases_unsolved=int(s["cases_unsolved"]))


def _train_records(folder: Path) -> float:
    path = folder / "metrics.json"
    return float(json.loads(path.read_text()).get("train_records", np.nan)) if path.is_file() else math.nan
