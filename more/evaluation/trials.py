"""Run a planner on a case suite: trials, recordings, resumable episode log, the two CSVs.

Trials run one at a time in this process by default, because the time columns (and the summary's
``time_s``) are only comparable when nothing else shares the machine. ``evaluate(fan=Fanout(workers=N))``
fans them out over processes or Ray actors (``more.infra.fanout``) for throughput: each worker has its own
worlds and planner copy, and since a trial depends only on its seed, every column but the times is
the same as a serial run's. This process alone writes the outputs, as the trials finish.
"""

from __future__ import annotations

import os
import shutil
import sys
import tempfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd
from tqdm import tqdm

from more.evaluation.episode import Episode, Trial, TrialSetup, run_episode
from more.evaluation.metrics import EPISODE_COLUMNS, summarise
from more.infra.atomic import write_bytes, write_csv, write_json
from more.infra.fanout import Fanout
from more.infra.resume import open_log
from more.infra.seeding import trial_seed
from more.viz import NullRecorder, Recorder
from more.viz.view import live_url
from more.world.cases import Case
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


@dataclass(frozen=True)
class TrialPlan:
    """Which trials a run plays and records.

    Attributes:
        trials: trials per case.
        seed: the base seed; trial t of case c plays ``trial_seed(seed, c, t)``.
        record: ``RECORD_MODES`` (``record_mode`` reads the CLI's spellings).
    """

    trials: int = 1
    seed: int = 0
    record: str = "first"

    def __post_init__(self) -> None:
        if self.record not in RECORD_MODES:
            raise ValueError(f"record must be one of {RECORD_MODES}, got {self.record!r}")

    def items(self, cases: Sequence[Case]) -> list[Trial]:
        """Every (case, trial), in order, with its seed and whether it is recorded."""
        return [Trial(c, t, trial_seed(self.seed, c.name, t),
                      self.record in ("all", "live") or (self.record == "first" and t == 0))
                for c in cases for t in range(self.trials)]


@dataclass(frozen=True)
class RunLog:
    """Where a run writes and when it resumes: finished trials are appended to ``out/episodes.jsonl``
    as they end, so a killed run resumes where it stopped, but only a run of the same ``stamp`` (its
    resolved settings, inputs and code, ``more.infra.stamp``; ``more.infra.resume``): another run's
    log is a ``ResumeError``, or with ``resume`` False is moved aside and the trials played afresh."""

    out: Path
    stamp: Any = None
    resume: bool = True


Play = Callable[[Trial, Recorder | NullRecorder], Episode]
"""Runs one trial: ``play(trial, recorder) -> Episode``."""


@dataclass(frozen=True)
class _Job:
    """What a worker plays with: the setup and the torch threads it may use (N workers sharing the
    cores, not N x all cores)."""

    setup: TrialSetup
    torch_threads: int = 0


@dataclass
class _TrialWorker:
    setup: TrialSetup
    execution: World
    planning: World
    scratch: Path


def setup_trial_worker(job: _Job) -> _TrialWorker:
    """A worker's own execution and planning worlds, and a scratch folder for its recordings."""
    if job.torch_threads > 0 and "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(job.torch_threads)
    sim = job.setup.sim
    return _TrialWorker(job.setup, World(sim), World(sim), Path(tempfile.mkdtemp(prefix="more-trials-")))


def close_trial_worker(worker: _TrialWorker) -> None:
    worker.execution.close()
    worker.planning.close()
    shutil.rmtree(worker.scratch, ignore_errors=True)


def play_trial(worker: _TrialWorker, item: Trial) -> tuple[dict, bytes | None]:
    """One trial on a worker: its episode row, and its recording's bytes when it is recorded (the
    caller writes them into the output folder, which the worker may not see)."""
    path = worker.scratch / f"{item.name}.rrd"
    recorder = Recorder(path) if item.record else NullRecorder()
    with recorder:
        ep = run_episode(worker.setup, item, worker.execution, worker.planning, recorder)
    if not item.record:
        return ep.row(), None
    data = path.read_bytes()
    path.unlink()
    return ep.row(), data


def evaluate(cases: Sequence[Case], setup: TrialSetup, plan: TrialPlan, log: RunLog, fan: Fanout | None = None,
             viewer: str | None = None) -> pd.DataFrame:
    """Every case x trial in simulation; returns the episodes table and writes the outputs of
    ``run_trials`` (``record="live"`` also streams each trial to the viewer at ``viewer``, default
    ``more.viz.view.live_url()``, and needs one local worker). One worker (the default) plays them
    one at a time in this process, as timing figures need; more fan the trials out
    (``more.infra.fanout``: local processes or Ray actors), each worker with its own two worlds and
    copy of the planner, for the same rows but the time columns."""
    fan = fan or Fanout()
    if plan.record == "live" and (fan.workers > 1 or fan.executor != "local"):
        raise ValueError(f"record=live streams from this process: use workers=1 (not {fan.workers}, "
                         f"executor={fan.executor})")
    if fan.workers <= 1 and fan.executor == "local":
        with World(setup.sim) as execution, World(setup.sim) as planning:
            def play(item: Trial, recorder: Recorder | NullRecorder) -> Episode:
                return run_episode(setup, item, execution, planning, recorder)

            return run_trials(cases, setup.label, plan, log, play, viewer)
    threads = max(1, (os.cpu_count() or 1) // fan.workers) if fan.executor == "local" else 0
    job = _Job(setup, threads)

    def play_all(todo: list[Trial]) -> Iterator[tuple[Trial, dict]]:
        with fan.map(play_trial, todo, setup_trial_worker, (job,), close_trial_worker, name=lambda t: t.name) as done:
            for item, (row, rrd) in done:
                if rrd is not None:
                    write_bytes(log.out / f"{item.name}.rrd", rrd)
                yield item, row

    return _run(cases, setup.label, plan, log, play_all)


def run_trials(cases: Sequence[Case], label: str, plan: TrialPlan, log: RunLog, play: Play,
               viewer: str | None = None) -> pd.DataFrame:
    """Play every case x trial of ``plan`` with ``play``, one at a time in this process (``label``
    names the progress bar); returns the episodes table and writes ``episodes.csv``,
    ``summary.csv`` (and its row as ``summary.json``, DVC metrics) and the recordings into
    ``log.out``, resuming as ``RunLog`` says."""
    live = (viewer or live_url()) if plan.record == "live" else None

    def play_all(todo: list[Trial]) -> Iterator[tuple[Trial, dict]]:
        for item in todo:
            recorder = (Recorder(log.out / f"{item.name}.rrd", live=live) if item.record else NullRecorder())
            with recorder:
                ep = play(item, recorder)
            yield item, ep.row()

    return _run(cases, label, plan, log, play_all)


def _run(cases: Sequence[Case], label: str, plan: TrialPlan, log: RunLog,
         play_all: Callable[[list[Trial]], Iterator[tuple[Trial, dict]]]) -> pd.DataFrame:
    out = log.out
    out.mkdir(parents=True, exist_ok=True)
    every = plan.items(cases)
    with open_log(out / "episodes.jsonl", log.stamp, log.resume) as sink:
        done = {(r["case"], int(r["trial"]), int(r["seed"])): r for r in sink.rows}
        todo = [x for x in every if (x.case.name, x.trial, x.seed) not in done]
        bar = tqdm(total=len(every), initial=len(every) - len(todo), desc=label, unit="trial", dynamic_ncols=True)
        try:
            for item, row in play_all(todo):  # in the order they finish
                sink.append(row)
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


__all__ = ["evaluate", "run_trials", "TrialPlan", "RunLog", "Trial", "TrialSetup", "play_trial", "trial_seed",
           "record_mode", "Episode"]
