"""Planning worlds in worker processes: the parallel search's transitions (``planner.workers=N``).

Each worker is a spawned process (``more.fanout.start_process``, the fan-out's worker loop) with
its own PyBullet planning world, built once when the pool starts: once per evaluation run, as the
planner keeps its pool across episodes and decisions. A job is ``(snapshot, push, seed, expand)``;
the worker adopts the case's blocks when they changed (sent once per worker and case), simulates
the push from the snapshot and answers the ``Step`` (``PlanningModel.step_sampled``); jobs are
submitted and collected by ticket, so the search takes answers in its own order, whichever worker
was faster.
Jobs are pure functions of their inputs, so a job whose worker died is simply run again on a fresh
worker and gives the same answer: a killed worker costs time, never a different tree. After
``retries`` deaths on one job the search fails with ``WorkerError``. Death is seen through the
process sentinel: no wall-clock timeout in the search (only stopping a worker waits a bounded grace).
"""

from __future__ import annotations

import contextlib
import dataclasses
import sys
import weakref
from collections import deque
from collections.abc import Hashable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import wait
from multiprocessing.shared_memory import SharedMemory

import numpy as np

from more.actions import SamplerConfig
from more.fanout import start_process, stop_processes
from more.grasp.base import GraspEvaluator
from more.planning import PlanningModel
from more.search.types import Step
from more.sim.config import SimConfig
from more.sim.observation import Observation
from more.sim.workspace import WORKSPACE
from more.sim.world import Scene, Snapshot, World

Job = tuple[Snapshot, Hashable, int, bool]
"""(snapshot to step from, push, candidate shuffle seed, sample the new state's candidates)."""


class WorkerError(RuntimeError):
    """A planning worker died more often than allowed, or a job raised in it."""


@dataclass(frozen=True)
class WorkerSpec:
    """What every worker builds its planning model from (picklable).

    Attributes:
        sim: the planning world's settings. grasp: scores states (terminal check and reward).
        sampler: push candidate settings. terminal_threshold: grasp score above which a state is graspable.
    """

    sim: SimConfig
    grasp: GraspEvaluator
    sampler: SamplerConfig
    terminal_threshold: float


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
                                  terminal_threshold=spec.terminal_threshold), _ObservationSlot(slot))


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
    out = worker.model.step_sampled(snapshot, action, seed, expand)
    if not out.valid:
        return out, None
    worker.slot.put(out.observation)
    lean = dataclasses.replace(out, state=dataclasses.replace(out.state, observation=None), observation=None)
    return lean, out.observation.target_label


def _with_observation(step: Step, obs: Observation) -> Step:
    return dataclasses.replace(step, state=dataclasses.replace(step.state, observation=obs), observation=obs)


class SimulationPool:
    """``workers`` planning processes (see the module docstring).

    Attributes:
        spec: what each worker builds. workers: process count. retries: worker deaths tolerated per
            job (each re-runs the dead worker's job on a fresh worker).
        restarts: workers restarted so far (a diagnostic).
    """

    def __init__(self, spec: WorkerSpec, workers: int, retries: int = 2) -> None:
        if workers < 1:
            raise ValueError(f"planner.workers must be >= 1, got {workers}")
        self.spec, self.workers, self.retries = spec, int(workers), int(retries)
        self.restarts = 0
        self._slots = [_ObservationSlot() for _ in range(self.workers)]
        self._procs = [self._start(k) for k in range(self.workers)]
        self._known: list[Scene | None] = [None] * self.workers  # the scene each worker holds
        self._next = 0
        self._queue: deque[tuple[int, Scene, Job]] = deque()
        self._done: dict[int, Step] = {}
        self._dropped: set[int] = set()
        self._tries: dict[int, int] = {}
        self._finalizer = weakref.finalize(self, _shutdown, self._procs, self._slots)

    def _start(self, k: int):
        return start_process(run_job, setup_worker, (self.spec, self._slots[k].name), close_worker)

    def _replace(self, k: int) -> None:
        stop_processes([self._procs[k]])
        self._procs[k] = self._start(k)
        self._known[k] = None
        self.restarts += 1

    @property
    def pids(self) -> list[int]:
        return [w.proc.pid for w in self._procs]

    def submit(self, scene: Scene, job: Job) -> int:
        """Queue ``job`` (sent at once when a worker is free); returns its ticket."""
        if not self._procs:
            raise WorkerError("the planning pool is closed")
        ticket = self._next
        self._next += 1
        self._queue.append((ticket, scene, job))
        self._pump(block=False)
        return ticket

    def collect(self, ticket: int) -> Step:
        """The ticket's Step, waiting for it (other answers that arrive meanwhile are kept)."""
        while ticket not in self._done:
            if ticket in self._dropped or not (self._queue or any(w.job for w in self._procs)):
                raise WorkerError(f"planning job {ticket} was never submitted or was cancelled")
            self._pump(block=True)
        return self._done.pop(ticket)

    def cancel(self, ticket: int) -> None:
        """Forget the ticket: a queued job is not sent, a running one's answer is dropped on arrival."""
        if self._done.pop(ticket, None) is None:
            queued = [q for q in self._queue if q[0] == ticket]
            for q in queued:
                self._queue.remove(q)
            if not queued:
                self._dropped.add(ticket)

    def run(self, scene: Scene, jobs: Sequence[Job]) -> list[Step]:
        """Every job's Step, in order (submit all, then collect all)."""
        return [self.collect(t) for t in [self.submit(scene, job) for job in jobs]]

    def _pump(self, block: bool) -> None:
        """Send queued jobs to idle workers; with ``block``, wait for at least one answer or death."""
        try:
            for k, w in enumerate(self._procs):
                if self._queue and w.job is None:
                    ticket, scene, job = self._queue.popleft()
                    w.job = (ticket, (scene, job))
                    with contextlib.suppress(BrokenPipeError, ConnectionResetError, OSError):
                        w.conn.send((ticket, (None if self._known[k] is scene else scene, job)))
                        self._known[k] = scene  # found dead instead: its sentinel is handled below
            if not block:
                return
            busy = [w for w in self._procs if w.job is not None]
            ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
            for k, w in enumerate(self._procs):
                if w.job is None or not (w.conn in ready or w.proc.sentinel in ready):
                    continue
                answer = None
                with contextlib.suppress(EOFError, ConnectionResetError, OSError):
                    if w.conn.poll():
                        answer = w.conn.recv()
                ticket, (scene, job) = w.job
                if answer is None:  # died: the job goes to a fresh worker, first in line
                    self._tries[ticket] = self._tries.get(ticket, 0) + 1
                    code = w.proc.exitcode
                    self._replace(k)
                    if self._tries[ticket] > self.retries:
                        raise WorkerError(f"planning worker {k} died (exit code {code}) while simulating "
                                          f"{job[1]!r}, {self._tries[ticket]} time(s); {self.retries} "
                                          f"retries allowed")
                    self._queue.appendleft((ticket, scene, job))
                    continue
                w.job = None
                kind, _, body = answer
                if kind != "ok":
                    detail = body[1] if kind == "error" else body
                    raise WorkerError(f"planning worker {k} failed on {job[1]!r}:\n{detail}")
                step, label = body
                self._tries.pop(ticket, None)
                if ticket in self._dropped:
                    self._dropped.discard(ticket)
                    continue
                self._done[ticket] = step if label is None else _with_observation(step, self._slots[k].take(label))
        except BaseException:
            # A failing pool keeps no job or answer that a later search could take for its own.
            for k, w in enumerate(self._procs):
                if w.job is not None:
                    self._replace(k)
            self._queue.clear()
            self._done.clear()
            self._dropped.clear()
            raise

    def close(self) -> None:
        """Stop every worker (also done when the pool is garbage-collected or the program exits)."""
        self._finalizer()

    def __enter__(self) -> SimulationPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _shutdown(procs: list, slots: list[_ObservationSlot]) -> None:
    stop_processes(procs)
    procs.clear()
    for slot in slots:
        slot.close(unlink=True)
    slots.clear()
