"""Run a planner on a case suite: trials, recordings, resumable episode log, the two CSVs.

Trials run one at a time in this process by default, because the time columns (and the summary's
``time_s``) are only comparable when nothing else shares the machine. ``evaluate(workers=N)`` fans
them out over processes or Ray actors (``more.infra.fanout``) for throughput: each worker has its own
worlds and planner copy, and since a trial depends only on its seed, every column but the times is
the same as a serial run's. This process alone writes the outputs, as the trials finish.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm import tqdm

from more.evaluation.episode import Episode, EpisodeConfig, run_episode
from more.evaluation.metrics import EPISODE_COLUMNS, summarise
from more.infra.atomic import write_bytes, write_csv, write_json
from more.infra.fanout import Fanout, RayConfig
from more.infra.resume import open_log
from more.infra.seeding import trial_seed
from more.planning.planners import Planner
from more.viz import NullRecorder, Recorder
from more.viz.view import live_url
from more.world.cases import Case
from more.world.config import SimConfig
from more.world.grasp import GraspEvaluator
from more.world.world import World

RECORD_MODES = ("first", "all", "none", "live")
"""first: the first trial of each case; all; none; live: all, each also streamed to a running viewer."""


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


@dataclass(frozen=True)
class Trial:
    """One (case, trial) work item: its seed, and whether it is recorded."""

    case: Case
    trial: int
    seed: int
    record: bool

    @property
    def name(self) -> str:
        return f"{self.case.name}-t{self.trial}"


@dataclass(frozen=True)
class SimTrials:
    """What a worker needs to play simulated trials (picklable: a planner holding a torch PPN prior
    pickles with its weights, so a worker gets the very network the caller loaded)."""

    planner: Planner
    sim: SimConfig
    grasp: GraspEvaluator
    planning_grasp: GraspEvaluator | None
    episode: EpisodeConfig | None
    torch_threads: int = 0


@dataclass
class _TrialWorker:
    job: SimTrials
    execution: World
    planning: World
    scratch: Path


def setup_trial_worker(job: SimTrials) -> _TrialWorker:
    """A worker's own execution and planning worlds, and a scratch folder for its recordings."""
    if job.torch_threads > 0 and "torch" in sys.modules:  # N workers sharing the cores, not N x all cores
        sys.modules["torch"].set_num_threads(job.torch_threads)
    return _TrialWorker(job, World(job.sim), World(job.sim), Path(tempfile.mkdtemp(prefix="more-trials-")))


def close_trial_worker(worker: _TrialWorker) -> None:
    worker.execution.close()
    worker.planning.close()
    shutil.rmtree(worker.scratch, ignore_errors=True)


def play_trial(worker: _TrialWorker, item: Trial) -> tuple[dict, bytes | None]:
    """One trial on a worker: its episode row, and its recording's bytes when it is recorded (the
    caller writes them into the output folder, which the worker may not see)."""
    j = worker.job
    path = worker.scratch / f"{item.name}.rrd"
    recorder = Recorder(path) if item.record else NullRecorder()
    with recorder:
        ep = run_episode(item.case, item.trial, item.seed, j.planner, worker.execution, worker.planning, j.grasp,
                         j.episode, recorder, j.planning_grasp)
    if not item.record:
        return ep.row(), None
    data = path.read_bytes()
    path.unlink()
    return ep.row(), data


def evaluate(cases: Sequence[Case], planner: Planner, sim: SimConfig, grasp: GraspEvaluator, trials: int,
             seed: int, out: Path, record: str = "first", episode: EpisodeConfig | None = None,
             planning_grasp: GraspEvaluator | None = None, workers: int = 1, executor: str = "local",
             ray: RayConfig | Mapping | None = None, stamp: Any = None, resume: bool = True,
             viewer: str | None = None) -> pd.DataFrame:
    """Every case x trial in simulation; returns the episodes table and writes the outputs of
    ``run_trials`` (``record="live"`` also streams each trial to the viewer at ``viewer``, default
    ``more.viz.view.live_url()``, and needs ``workers=1``). ``workers=1`` (the default) plays them
    one at a time in this process, as timing figures need; more fan the trials out
    (``more.infra.fanout``: ``executor`` local or ray), each worker with its own two worlds and copy
    of the planner, for the same rows but the time columns."""
    if record == "live" and (workers > 1 or executor != "local"):
        raise ValueError(f"record=live streams from this process: use workers=1 (not {workers}, executor={executor})")
    if workers <= 1 and executor == "local":
        with World(sim) as execution, World(sim) as planning:
            def play(case: Case, trial: int, s: int, recorder: Recorder | NullRecorder) -> Episode:
                return run_episode(case, trial, s, planner, execution, planning, grasp, episode, recorder,
                                   planning_grasp)

            return run_trials(cases, planner, trials, seed, out, play, record, stamp, resume, viewer)
    threads = max(1, (os.cpu_count() or 1) // workers) if executor == "local" else 0
    job = SimTrials(planner, sim, grasp, planning_grasp, episode, threads)
    fan = Fanout(executor, workers, RayConfig.of(ray))

    def play_all(todo: list[Trial]) -> Iterator[tuple[Trial, dict]]:
        with fan.map(play_trial, todo, setup_trial_worker, (job,), close_trial_worker, name=lambda t: t.name) as done:
            for item, (row, rrd) in done:
                if rrd is not None:
                    write_bytes(out / f"{item.name}.rrd", rrd)
                yield item, row

    return _run(cases, planner, trials, seed, out, record, play_all, stamp, resume)


def run_trials(cases: Sequence[Case], planner: Planner, trials: int, seed: int, out: Path, play: Play,
               record: str = "first", stamp: Any = None, resume: bool = True,
               viewer: str | None = None) -> pd.DataFrame:
    """Play every case x trial with ``play``, one at a time in this process; returns the episodes
    table and writes ``episodes.csv``, ``summary.csv`` (and its row as ``summary.json``, DVC metrics)
    and the recordings into ``out``. Finished trials are appended to ``episodes.jsonl`` as they end,
    so a killed run resumes where it stopped, but only a run of the same ``stamp`` (its resolved
    settings, inputs and code, ``more.infra.stamp``; ``more.infra.resume``): another run's log is a
    ``ResumeError``, or with ``resume`` False is moved aside and the trials are played afresh."""

    live = (viewer or live_url()) if record == "live" else None

    def play_all(todo: list[Trial]) -> Iterator[tuple[Trial, dict]]:
        for item in todo:
            recorder = (Recorder(out / f"{item.name}.rrd", live=live) if item.record else NullRecorder())
            with recorder:
                ep = play(item.case, item.trial, item.seed, recorder)
            yield item, ep.row()

    return _run(cases, planner, trials, seed, out, record, play_all, stamp, resume)


def _run(cases: Sequence[Case], planner: Planner, trials: int, seed: int, out: Path, record: str,
         play_all: Callable[[list[Trial]], Iterator[tuple[Trial, dict]]], stamp: Any, resume: bool) -> pd.DataFrame:
    out.mkdir(parents=True, exist_ok=True)
    every = [Trial(c, t, trial_seed(seed, c.name, t), record in ("all", "live") or (record == "first" and t == 0))
             for c in cases for t in range(trials)]
    with open_log(out / "episodes.jsonl", stamp, resume) as log:
        done = {(r["case"], int(r["trial"]), int(r["seed"])): r for r in log.rows}
        todo = [x for x in every if (x.case.name, x.trial, x.seed) not in done]
        bar = tqdm(total=len(every), initial=len(every) - len(todo), desc=f"{planner.name}-{planner.budget}",
                   unit="trial", dynamic_ncols=True)
        try:
            for item, row in play_all(todo):  # in the order they finish
                log.append(row)
                done[(item.case.name, item.trial, item.seed)] = row
                bar.update()
                bar.set_postfix(case=item.case.name, ok=row["completed"], actions=row["num_actions"])
        finally:
            bar.close()
    wanted = {(x.case.name, x.trial, x.seed) for x in every}
    rows = [r for k, r in done.items() if k in wanted]
    table = pd.DataFrame(rows)
    extra = [c for c in table.columns if c not in EPISODE_COLUMNS]
    table = table[EPISODE_COLUMNS + extra].sort_values(["case", "trial"]).reset_index(drop=True)
    write_csv(out / "episodes.csv", table)
    summary = summarise(table)
    write_csv(out / "summary.csv", summary)
    write_json(out / "summary.json", summary.iloc[0].to_dict())  # DVC metrics; NaN (nothing solved) -> null
    return table


__all__ = ["evaluate", "run_trials", "Trial", "SimTrials", "play_trial", "trial_seed", "record_mode", "Episode"]
