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
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from more.evaluation.episode import Trial, TrialSetup, run_episode
from more.infra.atomic import remove_stale, write_json
from more.infra.fanout import Fanout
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
from more.world.cases import Case, dumps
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
class Collection:
    """Where a collection writes and what identifies it.

    Attributes:
        folder: the dataset folder (one sub-folder per shard, ``manifest.json``).
        seed: the base seed of the shards' trials, part of the folder's identity.
        settings: how a shard is played (a stamp; default: ``default_settings`` of the setup); a
            folder collected under other settings or seed is refused.
        stats: where this run's figures go (kept out of the folder, so that the folder depends only
            on what was collected); None: not written.
    """

    folder: Path
    seed: int = 0
    settings: dict | None = None
    stats: Path | None = None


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
    setup: TrialSetup
    execution: World
    planning: World


def setup_worker(setup: TrialSetup) -> _Worker:
    """One worker's state: the two PyBullet clients every shard it plays reuses."""
    return _Worker(setup, World(setup.sim), World(setup.sim))


def close_worker(worker: _Worker) -> None:
    worker.execution.close()
    worker.planning.close()


def play_shard(worker: _Worker, spec: ShardSpec) -> PlayedShard:
    """Play one shard's episode; the files come back to the caller, which alone writes the dataset
    folder (a worker may run on a machine that cannot see it)."""
    writer = ShardWriter()
    ep = run_episode(worker.setup, Trial(spec.case, spec.trial, spec.seed), worker.execution, worker.planning,
                     on_search=lambda _step, result: writer.add_tree(result.root))
    meta = {"arrangement": spec.arrangement, "case_digest": case_digest(spec.case), "switch": spec.switch,
            "trial": spec.trial, "seed": spec.seed,
            "case": spec.case.name, "objects": len(spec.case.objects), "completed": ep.completed,
            "num_actions": ep.num_actions, "reason": ep.reason, "simulations": ep.simulations}
    return PlayedShard(spec.name, writer.files(meta), len(writer.records), writer.decisions)


def case_digest(case: Case) -> str:
    """Hash of a case's file text: a shard name must keep meaning the same arrangement."""
    return digest({"case": dumps(case)})


def default_settings(setup: TrialSetup) -> dict:
    """A stamp of the setup's own description, for callers without a config (tests, notebooks)."""
    def describe(obj) -> str:
        if dataclasses.is_dataclass(obj):
            return repr(obj)
        return f"{type(obj).__module__}.{type(obj).__qualname__}({getattr(obj, 'config', '')!r})"

    return stamp({k: describe(getattr(setup, k)) for k in ("planner", "sim", "grasp", "planning_grasp", "episode")})


def collect(target: Collection, specs: Sequence[ShardSpec], setup: TrialSetup, fan: Fanout,
            progress: bool = True) -> dict:
    """Play every missing shard of ``specs`` into ``target.folder`` with ``fan`` (one worker: in this
    process; more: local processes or Ray actors, ``more.infra.fanout``), and write
    ``manifest.json``. A folder collected under other settings or seed is refused, and so is a
    shard whose name now stands for another arrangement. Adding arrangements, switches or trials
    extends a folder, whatever the backend or worker count of each run (neither is a setting).
    Returns the manifest plus ``run``: this call's shards, records, seconds and transitions per
    minute, also written to ``target.stats`` when given."""
    folder, seed, stats = Path(target.folder), target.seed, target.stats
    folder.mkdir(parents=True, exist_ok=True)
    settings = target.settings or default_settings(setup)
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
    t0 = time.perf_counter()
    records = 0
    bar = tqdm(total=len(todo), desc="push shards", unit="shard", disable=not progress, dynamic_ncols=True)
    try:
        with fan.map(play_shard, todo, setup_worker, (setup,), close_worker, name=lambda s: s.name) as played:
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
