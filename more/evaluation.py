"""Run a planner on a case suite: trials, recordings, resumable episode log, the two CSVs."""

from __future__ import annotations

import json
import zlib
from collections.abc import Callable, Sequence
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from more.cases import Case
from more.episode import Episode, EpisodeConfig, run_episode
from more.grasp.base import GraspEvaluator
from more.metrics import EPISODE_COLUMNS, summarise
from more.planner import Planner
from more.record import NullRecorder, Recorder
from more.sim.config import SimConfig
from more.sim.world import World

RECORD_MODES = ("first", "all", "none")


def trial_seed(seed: int, case: str, trial: int) -> int:
    """The seed of one trial: a function of the run's seed, the case's name and the trial index."""
    return (seed * 1_000_003 + zlib.crc32(case.encode()) * 101 + trial) % 2**32


def record_mode(value: object) -> str:
    """``record`` from the CLI: first | all | none; booleans as in ``record=false``."""
    if isinstance(value, bool) or value is None:
        return "first" if value else "none"
    mode = str(value).lower()
    if mode in ("false", "0", "off"):
        return "none"
    if mode in ("true", "1", "on"):
        return "first"
    if mode not in RECORD_MODES:
        raise ValueError(f"record must be one of {RECORD_MODES} (or true/false), got {value!r}")
    return mode


Play = Callable[[Case, int, int, Recorder | NullRecorder], Episode]
"""Runs one trial: ``play(case, trial, trial_seed, recorder) -> Episode``."""


def evaluate(cases: Sequence[Case], planner: Planner, sim: SimConfig, grasp: GraspEvaluator, trials: int,
             seed: int, out: Path, record: str = "first", episode: EpisodeConfig | None = None,
             planning_grasp: GraspEvaluator | None = None) -> pd.DataFrame:
    """Every case x trial in simulation (one execution and one planning world); returns the episodes
    table and writes the outputs of ``run_trials``."""
    with World(sim) as execution, World(sim) as planning:
        def play(case: Case, trial: int, s: int, recorder: Recorder | NullRecorder) -> Episode:
            return run_episode(case, trial, s, planner, execution, planning, grasp, episode, recorder, planning_grasp)

        return run_trials(cases, planner, trials, seed, out, play, record)


def run_trials(cases: Sequence[Case], planner: Planner, trials: int, seed: int, out: Path, play: Play,
               record: str = "first") -> pd.DataFrame:
    """Play every case x trial; returns the episodes table and writes ``episodes.csv``, ``summary.csv``
    (and its row as ``summary.json``, DVC metrics) and the recordings into ``out``. Finished trials
    are appended to ``episodes.jsonl`` as they end, so a killed run resumes where it stopped (same
    planner, budget and seeds)."""
    out.mkdir(parents=True, exist_ok=True)
    log = out / "episodes.jsonl"
    done = _finished(log, planner)
    todo = [(c, t) for c in cases for t in range(trials)]
    with log.open("a") as sink:
        bar = tqdm(todo, desc=f"{planner.name}-{planner.budget}", unit="trial", dynamic_ncols=True)
        for case, trial in bar:
            s = trial_seed(seed, case.name, trial)
            if (case.name, trial, s) in done:
                continue
            rec_on = record == "all" or (record == "first" and trial == 0)
            recorder = Recorder(out / f"{case.name}-t{trial}.rrd") if rec_on else NullRecorder()
            with recorder:
                ep = play(case, trial, s, recorder)
            sink.write(json.dumps(ep.row()) + "\n")
            sink.flush()
            done[(case.name, trial, s)] = ep.row()
            bar.set_postfix(case=case.name, ok=ep.completed, actions=ep.num_actions)
    wanted = {(c.name, t, trial_seed(seed, c.name, t)) for c, t in todo}
    rows = [r for k, r in done.items() if k in wanted]
    table = pd.DataFrame(rows)
    extra = [c for c in table.columns if c not in EPISODE_COLUMNS]
    table = table[EPISODE_COLUMNS + extra].sort_values(["case", "trial"]).reset_index(drop=True)
    write_csv(table, out / "episodes.csv")
    summary = summarise(table)
    write_csv(summary, out / "summary.csv")
    write_json(summary.iloc[0].to_dict(), out / "summary.json")
    return table


def _finished(log: Path, planner: Planner) -> dict[tuple[str, int, int], dict]:
    done: dict[tuple[str, int, int], dict] = {}
    if log.is_file():
        for line in log.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue  # a line cut short by a kill: that trial runs again
            if row.get("planner") == planner.name and row.get("budget") == planner.budget:
                done[(row["case"], int(row["trial"]), int(row["seed"]))] = row
    return done


def write_json(row: dict, path: Path) -> None:
    """A flat record as JSON (DVC metrics), written atomically; NaN (no case solved) becomes null."""
    clean = {k: (None if isinstance(v, float) and v != v else v.item() if hasattr(v, "item") else v)
             for k, v in row.items()}
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(clean, indent=2) + "\n")
    tmp.replace(path)


def write_csv(table: pd.DataFrame, path: Path) -> None:
    """``table`` as CSV, written atomically (a killed run never leaves half a file)."""
    tmp = path.with_suffix(".csv.tmp")
    table.to_csv(tmp, index=False)
    tmp.replace(path)


__all__ = ["evaluate", "run_trials", "trial_seed", "record_mode", "write_csv", "write_json", "Episode"]
