"""MCTS as the PPN's data generator (paper §IV-C, reference-facts §10 "Data written by MCTS").

Each (arrangement, switch, trial) is one shard: the episode plays the arrangement with object
``switch`` as the target (``Case.switch_target``, colours swapped as the reference does) under the
collection search settings (N_max 300, early stop only after 50 iterations, depth 4), and every search
tree of it is dumped (``more.push.store``). Unlike the reference as shipped (§13.4), trees are saved
with early stopping on.

Shards run in worker processes (spawned, one execution and one planning PyBullet client each). A
shard's content depends only on the settings and its seed (``trial_seed(seed, shard name, trial)``),
never on the worker that ran it, so a rerun of a killed collection runs only the missing shards and
the folder ends up the same as an uninterrupted run.
"""

from __future__ import annotations

import dataclasses
import json
import multiprocessing as mp
import queue
import shutil
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path

from tqdm import tqdm

from more.cases import Case, dumps
from more.episode import EpisodeConfig, run_episode
from more.evaluation import trial_seed
from more.grasp.base import GraspEvaluator
from more.planner import TreePlanner
from more.push.store import DatasetError, ShardWriter, check_folder, digest, shard_paths, write_manifest
from more.sim.config import SimConfig
from more.sim.world import World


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


_STATE: dict = {}


def _init_worker(collector: Collector, progress: mp.Queue | None) -> None:
    _STATE.update(collector=collector, progress=progress,
                  execution=World(collector.sim), planning=World(collector.sim))


def _close_worker() -> None:
    for key in ("execution", "planning"):
        world = _STATE.pop(key, None)
        if world is not None:
            world.close()


def play_shard(spec: ShardSpec, folder: str) -> tuple[str, int, int]:
    """Play one shard's episode and write it; returns (name, records, decisions). Runs in a worker
    (after ``_init_worker``) or in the calling process."""
    c: Collector = _STATE["collector"]
    writer = ShardWriter()
    sink = _STATE.get("progress")

    def on_search(_step, result) -> None:
        n = writer.add_tree(result.root)
        if sink is not None:
            sink.put(n)

    ep = run_episode(spec.case, spec.trial, spec.seed, c.planner, _STATE["execution"], _STATE["planning"], c.grasp,
                     c.episode, planning_grasp=c.planning_grasp, on_search=on_search)
    meta = {"arrangement": spec.arrangement, "case_digest": case_digest(spec.case), "switch": spec.switch,
            "trial": spec.trial, "seed": spec.seed,
            "case": spec.case.name, "objects": len(spec.case.objects), "completed": ep.completed,
            "num_actions": ep.num_actions, "reason": ep.reason, "simulations": ep.simulations}
    writer.write(Path(folder) / spec.name, meta)
    return spec.name, len(writer.records), writer.decisions


def case_digest(case: Case) -> str:
    """Hash of a case's file text: a shard name must keep meaning the same arrangement."""
    return digest({"case": dumps(case)})


def _drain(sink: mp.Queue, report) -> None:
    while True:
        try:
            report(sink.get_nowait())
        except queue.Empty:
            return


def default_settings(collector: Collector) -> dict:
    def describe(obj) -> str:
        if dataclasses.is_dataclass(obj):
            return repr(obj)
        return f"{type(obj).__module__}.{type(obj).__qualname__}({getattr(obj, 'config', '')!r})"

    return {k: describe(getattr(collector, k)) for k in ("planner", "sim", "grasp", "planning_grasp", "episode")}


def collect(folder: str | Path, specs: Sequence[ShardSpec], collector: Collector, seed: int, workers: int = 2,
            settings: dict | None = None, progress: bool = True, stats: str | Path | None = None) -> dict:
    """Play every missing shard of ``specs`` into ``folder`` with ``workers`` processes (1: in this
    process) and write ``manifest.json``. ``settings`` (default: the collector's description) say how a
    shard is played; a folder collected under other settings or seed is refused, and so is a shard
    whose name now stands for another arrangement. Adding arrangements, switches or trials extends a
    folder. Returns the manifest plus ``run``: this call's shards, records, seconds and transitions
    per minute, also written to ``stats`` when given (kept out of the dataset folder, so the folder
    depends only on what was collected)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    settings = settings or default_settings(collector)
    check_folder(folder, settings, seed)
    write_manifest(folder, settings, seed)  # marks the folder as this collection's before any shard lands
    for stale in folder.glob(".*.tmp*"):
        if stale.is_dir():  # a shard a killed worker was writing
            shutil.rmtree(stale, ignore_errors=True)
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

    def report(n_new: int) -> None:
        nonlocal records
        records += n_new
        rate = records / max(time.perf_counter() - t0, 1e-9)
        bar.set_postfix(transitions=records, per_s=f"{rate:.1f}", per_min=f"{60 * rate:.0f}")

    try:
        if workers <= 1 or len(todo) <= 1:
            _init_worker(collector, None)
            try:
                for spec in todo:
                    _, n, _ = play_shard(spec, str(folder))
                    report(n)
                    bar.update()
            finally:
                _close_worker()
        else:
            ctx = mp.get_context("spawn")
            sink = ctx.Queue()
            with ProcessPoolExecutor(min(workers, len(todo)), mp_context=ctx, initializer=_init_worker,
                                     initargs=(collector, sink)) as pool:
                pending = {pool.submit(play_shard, s, str(folder)) for s in todo}
                while pending:
                    finished, pending = wait(pending, timeout=0.5, return_when=FIRST_COMPLETED)
                    for fut in finished:
                        fut.result()  # a worker's exception surfaces here, naming the shard in its traceback
                        bar.update()
                    _drain(sink, report)
            _drain(sink, report)
    finally:
        bar.close()
    seconds = time.perf_counter() - t0
    manifest = write_manifest(folder, settings, seed)
    run = {"shards": len(todo), "records": records, "seconds": round(seconds, 2), "workers": workers,
           "transitions_per_min": round(60 * records / seconds, 1) if seconds > 0 and todo else None}
    if stats is not None:
        Path(stats).parent.mkdir(parents=True, exist_ok=True)
        Path(stats).write_text(json.dumps(run, indent=2) + "\n")
    return {**manifest, "run": run}
