"""MCTS as the PPN's data generator (paper §IV-C, docs/REFERENCE.md §10 "Data written by MCTS").

Each (arrangement, switch, trial) is one shard: the episode plays the arrangement with object
``switch`` as the target (``Case.switch_target``, colours swapped as the reference does) under the
collection search settings (N_max 300, early stop only after 50 iterations, depth 4), and every search
tree of it is dumped (``more.learning.ppn.store``). Unlike the reference as shipped (§13.4), trees are saved
with early stopping on.

Shards run on workers (``more.infra.fanout``: local processes or Ray actors, one execution and one planning
PyBullet client each) and come back as files that this process writes into the dataset folder. A
shard's content depends only on the settings and its seed (``trial_seed(seed, shard name, trial)``),
never on the worker or backend that ran it, so a rerun of a killed collection runs only the missing
shards and the folder ends up the same as an uninterrupted run, on one worker or many.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from more.evaluation.episode import EpisodeConfig, run_episode
from more.infra.atomic import remove_stale, write_json
from more.infra.fanout import Fanout, RayConfig
from more.infra.seeding import trial_seed
from more.infra.stamp import digest, stamp
from more.learning.datasets import DatasetError
from more.learning.ppn.store import (
    ShardWriter,
    check_folder,
    shard_paths,
    write_manifest,
    write_shard_files,
)
from more.planning.planners import TreePlanner
from more.world.cases import Case, dumps
from more.world.config import SimConfig
from more.world.grasp import GraspEvaluator
from more.world.world import World


@dataclass(frozen=True)
class ShardSpec:
    """One unit of collection: ``case`` (already switched), its arrangement name, switch and trial."""

    case: Case
    arrangement: str
    switch: int
    trial: int
    seed: int

    @property
    def name(self) -> str:
        return f"{self.arrangement}-s{self.switch}-t{self.trial}"


@dataclass(frozen=True)
class Collector:
    """What every worker needs to play a shard (picklable)."""

    planner: TreePlanner
    sim: SimConfig
    grasp: GraspEvaluator
    planning_grasp: GraspEvaluator
    episode: EpisodeConfig


def shard_specs(arrangements: Sequence[Case], switches: Sequence[int], trials: int, seed: int) -> list[ShardSpec]:
    """Every (arrangement, switch, trial); switches beyond an arrangement's object count are skipped."""
    specs = []
    for case in arrangements:
        for k in switches:
            if not 0 <= int(k) < len(case.objects):
                continue
            switched = case.switch_target(int(k))
            for t in range(trials):
                name = f"{case.name}-s{k}-t{t}"
                specs.append(ShardSpec(switched, case.name, int(k), t, trial_seed(seed, name, t)))
    return specs


@dataclass(frozen=True)
class PlayedShard:
    """A played shard as a worker hands it back: its files (``ShardWriter.files``) and counts."""

    name: str
    files: dict[str, bytes]
    records: int
    decisions: int


@dataclass
class _Worker:
    collector: Collector
    execution: World
    planning: World


def setup_worker(collector: Collector) -> _Worker:
    """One worker's state: the two PyBullet clients every shard it plays reuses."""
    return _Worker(collector, World(collector.sim), World(collector.sim))


def close_worker(worker: _Worker) -> None:
    worker.execution.close()
    worker.planning.close()


def play_shard(worker: _Worker, spec: ShardSpec) -> PlayedShard:
    """Play one shard's episode; the files come back to the caller, which alone writes the dataset
    folder (a worker may run on a machine that cannot see it)."""
    c = worker.collector
    writer = ShardWriter()
    ep = run_episode(spec.case, spec.trial, spec.seed, c.planner, worker.execution, worker.planning, c.grasp,
                     c.episode, planning_grasp=c.planning_grasp,
                     on_search=lambda _step, result: writer.add_tree(result.root))
    meta = {"arrangement": spec.arrangement, "case_digest": case_digest(spec.case), "switch": spec.switch,
            "trial": spec.trial, "seed": spec.seed,
            "case": spec.case.name, "objects": len(spec.case.objects), "completed": ep.completed,
            "num_actions": ep.num_actions, "reason": ep.reason, "simulations": ep.simulations}
    return PlayedShard(spec.name, writer.files(meta), len(writer.records), writer.decisions)


def case_digest(case: Case) -> str:
    """Hash of a case's file text: a shard name must keep meaning the same arrangement."""
    return digest({"case": dumps(case)})


def default_settings(collector: Collector) -> dict:
    """A stamp of the collector's own description, for callers without a config (tests, notebooks)."""
    def describe(obj) -> str:
        if dataclasses.is_dataclass(obj):
            return repr(obj)
        return f"{type(obj).__module__}.{type(obj).__qualname__}({getattr(obj, 'config', '')!r})"

    return stamp({k: describe(getattr(collector, k)) for k in ("planner", "sim", "grasp", "planning_grasp", "episode")})


def collect(folder: str | Path, specs: Sequence[ShardSpec], collector: Collector, seed: int, workers: int = 2,
            settings: dict | None = None, progress: bool = True, stats: str | Path | None = None,
            executor: str = "local", ray: RayConfig | Mapping | None = None) -> dict:
    """Play every missing shard of ``specs`` into ``folder`` with ``workers`` workers (1: in this
    process) on ``executor`` (``local`` processes or ``ray`` actors, ``more.infra.fanout``), and write
    ``manifest.json``. ``settings`` (default: the collector's description) say how a shard is
    played; a folder collected under other settings or seed is refused, and so is a shard whose
    name now stands for another arrangement. Adding arrangements, switches or trials extends a
    folder, whatever the backend or worker count of each run (neither is a setting). Returns the
    manifest plus ``run``: this call's shards, records, seconds and transitions per minute, also
    written to ``stats`` when given (kept out of the dataset folder, so the folder depends only on
    what was collected)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    settings = settings or default_settings(collector)
    check_folder(folder, settings, seed)
    write_manifest(folder, settings, seed)  # marks the folder as this collection's before any shard lands
    remove_stale(folder)  # a shard a killed run was writing
    done = {p.name: p for p in shard_paths(folder)}
    todo = []
    for spec in specs:
        if spec.name not in done:
            todo.append(spec)
        elif json.loads((done[spec.name] / "meta.json").read_text()).get("case_digest") != case_digest(spec.case):
            raise DatasetError(f"{done[spec.name]}: holds another arrangement under this name (the case "
                               f"generator or its seed changed); use a new folder")
    fan = Fanout(executor, max(1, int(workers)), RayConfig.of(ray))
    t0 = time.perf_counter()
    records = 0
    bar = tqdm(total=len(todo), desc="push shards", unit="shard", disable=not progress, dynamic_ncols=True)
    try:
        with fan.map(play_shard, todo, setup_worker, (collector,), close_worker, name=lambda s: s.name) as played:
            for _, shard in played:  # as each finishes, so a killed run keeps every shard written so far
                write_shard_files(folder / shard.name, shard.files)
                records += shard.records
                rate = records / max(time.perf_counter() - t0, 1e-9)
                bar.set_postfix(transitions=records, per_s=f"{rate:.1f}", per_min=f"{60 * rate:.0f}")
                bar.update()
    finally:
        bar.close()
    seconds = time.perf_counter() - t0
    manifest = write_manifest(folder, settings, seed)
    run = {"shards": len(todo), "records": records, "seconds": round(seconds, 2), "workers": fan.workers,
           "executor": fan.executor,
           "transitions_per_min": round(60 * records / seconds, 1) if seconds > 0 and todo else None}
    if stats is not None:
        Path(stats).parent.mkdir(parents=True, exist_ok=True)
        write_json(stats, run)
    return {**manifest, "run": run}
