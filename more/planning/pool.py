"""Planning worlds in worker processes: where the parallel search's transitions are simulated
(``planner.workers=N``; the search sees them through ``more.planning.pooled.PooledModel``).

Each worker is a spawned process (``more.infra.dispatch``) with its own PyBullet planning world,
built once when the pool starts: once per evaluation run, as the planner keeps its pool across
episodes and decisions. A job is ``(snapshot, push, seed, expand)``; the worker adopts the case's
blocks when they changed (sent once per worker and case), simulates the push from the snapshot and
answers the ``Step`` (``PlanningModel.simulate``); jobs are submitted and collected by ticket, so the
search takes answers in its own order, whichever worker was faster.
Jobs are pure functions of their inputs, so a job whose worker died is simply run again on a fresh
worker and gives the same answer: a killed worker costs time, never a different tree. After
``retries`` deaths on one job the search fails with ``WorkerDied``. Death is seen through the
process sentinel: no wall-clock timeout in the search.
"""

from __future__ import annotations

import dataclasses
import sys
import weakref
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from functools import partial
from multiprocessing.shared_memory import SharedMemory

import numpy as np

from more.infra.dispatch import Dispatcher, WorkerError
from more.planning.model import PlanningModel
from more.search.types import Prior, Step
from more.world.config import SimConfig
from more.world.grasp import GraspEvaluator
from more.world.observation import Observation
from more.world.pushes import SamplerConfig
from more.world.workspace import WORKSPACE
from more.world.world import Scene, Snapshot, World

Job = tuple[Snapshot, Hashable, int, bool]
"""(snapshot to step from, push, candidate shuffle seed, sample the new state's candidates)."""


@dataclass(frozen=True)
class WorkerSpec:
    """What every worker builds its planning model from (picklable).

    Attributes:
        sim: the planning world's settings. grasp: scores states (terminal check and reward).
        sampler: push candidate settings. terminal_threshold: grasp score above which a state is graspable.
        prior: scores the candidates of the states the worker simulates (MORE's PPN, one thread per
            worker), so the search's prior costs the searching process nothing; None for MCTS.
    """

    sim: SimConfig
    grasp: GraspEvaluator
    sampler: SamplerConfig
    terminal_threshold: float
    prior: Prior | None = None


class _ObservationSlot:
    """One worker's observation in shared memory rather than through its pipe: pickling a 224 x 224
    observation (550 kB) and unpickling it cost ~1.2 ms per 34 ms transition. A worker holds one job
    at a time, and its answer is copied out before its next job is sent, so one slot per worker
    suffices."""

    def __init__(self, name: str | None = None, shape: tuple[int, int] = WORKSPACE.shape) -> None:
        h, w = shape
        # Workers share the pool's resource tracker (spawn hands it down), so attaching registers
        # nothing new and the pool's unlink is the one release.
        self.shm = SharedMemory(name=name, create=name is None, size=h * w * 11)
        buf = self.shm.buf
        self.color = np.ndarray((h, w, 3), np.uint8, buf, 0)
        self.height = np.ndarray((h, w), np.float32, buf, 3 * h * w)
        self.seg = np.ndarray((h, w), np.int32, buf, 7 * h * w)

    @property
    def name(self) -> str:
        return self.shm.name

    def put(self, obs: Observation) -> None:
        for dst, src in ((self.color, obs.color), (self.height, obs.height), (self.seg, obs.seg)):
            np.copyto(dst, src, casting="no")  # the same dtypes, bit for bit

    def take(self, target_label: int) -> Observation:
        return Observation(self.color.copy(), self.height.copy(), self.seg.copy(), target_label)

    def close(self, unlink: bool = False) -> None:
        del self.color, self.height, self.seg  # views into the buffer must go before it closes
        self.shm.close()
        if unlink:
            self.shm.unlink()


@dataclass
class _Planner:
    """A worker's state: its planning model, the case blocks it holds, its observation slot."""

    model: PlanningModel
    slot: _ObservationSlot
    scene: Scene | None = None
    adopted: bool = False


def setup_worker(spec: WorkerSpec, slot: str) -> _Planner:
    """A worker's own planning world (built once per pool, not per decision)."""
    if "torch" in sys.modules:  # a network evaluator: one thread per worker, the workers share the cores
        sys.modules["torch"].set_num_threads(1)
    return _Planner(PlanningModel(World(spec.sim), spec.grasp, np.random.default_rng(0), spec.sampler,
                                  terminal_threshold=spec.terminal_threshold, prior=spec.prior),
                    _ObservationSlot(slot))


def close_worker(worker: _Planner) -> None:
    worker.model.world.close()
    worker.slot.close()


def run_job(worker: _Planner, item: tuple[Scene | None, Job]) -> tuple[Step, int | None]:
    """One job; ``scene`` comes along only when it changed since this worker's last job. Answers the
    Step without its observation, which is left in the worker's slot, and the observation's target
    label (None: invalid, no observation)."""
    scene, (snapshot, action, seed, expand) = item
    if scene is not None:
        worker.scene, worker.adopted = scene, False
    if not worker.adopted:
        worker.model.world.adopt(worker.scene, snapshot)
        worker.adopted = True
    out = worker.model.simulate(snapshot, action, seed, expand)
    if not out.valid:
        return out, None
    worker.slot.put(out.observation)
    lean = dataclasses.replace(out, state=dataclasses.replace(out.state, observation=None), observation=None)
    return lean, out.observation.target_label


def _with_observation(step: Step, obs: Observation) -> Step:
    return dataclasses.replace(step, state=dataclasses.replace(step.state, observation=obs), observation=obs)


def _setup_args(spec: WorkerSpec, slots: list[_ObservationSlot], k: int) -> tuple[WorkerSpec, str]:
    return spec, slots[k].name


def _message(known: list[Scene | None], k: int, payload: tuple[Scene, Job]) -> tuple[Scene | None, Job]:
    """What worker ``k`` is sent: the scene only when it holds another one."""
    scene, job = payload
    sent = None if known[k] is scene else scene
    known[k] = scene
    return sent, job


def _receive(slots: list[_ObservationSlot], k: int, answer: tuple[Step, int | None]) -> Step:
    step, label = answer  # the observation is in worker k's slot until its next job
    return step if label is None else _with_observation(step, slots[k].take(label))


def _forget(known: list[Scene | None], k: int) -> None:
    known[k] = None


class SimulationPool:
    """``workers`` planning processes (see the module docstring).

    Attributes:
        spec: what each worker builds. workers: process count. retries: worker deaths tolerated per
            job (each re-runs the dead worker's job on a fresh worker).
    """

    def __init__(self, spec: WorkerSpec, workers: int, retries: int = 2) -> None:
        if workers < 1:
            raise ValueError(f"planner.workers must be >= 1, got {workers}")
        self.spec, self.workers, self.retries = spec, int(workers), int(retries)
        slots = [_ObservationSlot() for _ in range(self.workers)]
        known: list[Scene | None] = [None] * self.workers  # the scene each worker holds
        # the hooks hold the slots and scenes, never the pool: it stays collectable (its finalizer)
        self._dispatch = Dispatcher(run_job, setup_worker, partial(_setup_args, spec, slots), close_worker,
                                    workers=self.workers, retries=self.retries, name=lambda job: repr(job[1][1]),
                                    what="planning job", message=partial(_message, known),
                                    receive=partial(_receive, slots), restarted=partial(_forget, known))
        self._next = 0
        self._done: dict[int, Step] = {}
        self._finalizer = weakref.finalize(self, _shutdown, self._dispatch, slots)

    @property
    def restarts(self) -> int:
        """Workers restarted so far (a diagnostic)."""
        return self._dispatch.restarts

    @property
    def pids(self) -> list[int]:
        return [w.proc.pid for w in self._dispatch.processes]

    def submit(self, scene: Scene, job: Job) -> int:
        """Queue ``job`` (sent at once when a worker is free); returns its ticket."""
        ticket = self._next
        self._next += 1
        self._dispatch.submit(ticket, (scene, job))
        return ticket

    def collect(self, ticket: int) -> Step:
        """The ticket's Step, waiting for it (other answers that arrive meanwhile are kept)."""
        while ticket not in self._done:
            if not self._dispatch.holds(ticket):
                raise WorkerError(f"planning job {ticket} was never submitted or was cancelled")
            try:
                self._done.update(self._dispatch.wait())
            except BaseException:
                self._done.clear()  # a failing pool keeps no answer that a later search could take
                raise
        return self._done.pop(ticket)

    def cancel(self, ticket: int) -> None:
        """Forget the ticket: a queued job is not sent, a running one's answer is dropped on arrival."""
        if self._done.pop(ticket, None) is None:
            self._dispatch.cancel(ticket)

    def run(self, scene: Scene, jobs: Sequence[Job]) -> list[Step]:
        """Every job's Step, in order (submit all, then collect all)."""
        return [self.collect(t) for t in [self.submit(scene, job) for job in jobs]]

    def close(self) -> None:
        """Stop every worker (also done when the pool is garbage-collected or the program exits)."""
        self._finalizer()

    def __enter__(self) -> SimulationPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _shutdown(dispatch: Dispatcher, slots: list[_ObservationSlot]) -> None:
    dispatch.close()
    for slot in slots:
        slot.close(unlink=True)
    slots.clear()
