"""Map a function over work items in parallel, with per-worker state built once per worker.

A worker's state is what is too costly to build per item (two PyBullet worlds, a planner holding a
network), so each worker runs ``setup(*setup_args)`` once, then ``work(state, item)`` for every item
it is handed, then ``teardown(state)``. Items are handed out as workers free up, and results stream
back to the caller in completion order, so the caller (the only one that writes outputs) keeps its
resumable logs and progress bar up to date. The work must be a function of the item alone, never of
which worker ran it or what ran there before: then the outputs are the same for any worker count or
backend.

Backends:

* ``local``: spawned processes on this machine (``more.infra.dispatch``; ``workers=1``: in this
  process).
* ``ray``: one Ray actor per worker. ``RayConfig.address=None`` starts a local Ray instance with
  ``workers`` CPUs and shuts it down afterwards; ``auto`` or ``ray://host:10001`` joins a running
  cluster (only this driver disconnects at the end; the cluster stays up). Ray's usage statistics
  are switched off (``RAY_USAGE_STATS_ENABLED=0``, no dashboard) before Ray starts; a cluster
  started with ``ray start`` needs the same variable set there. Cluster nodes must be able to import
  ``more`` (the project installed in the same environment, or ``runtime_env``). Ray is an optional
  extra: without it, ``executor=ray`` raises an ``ImportError`` that says how to install it
  (``RAY_HINT``).

A worker that dies mid-item (a segfault, the OOM killer, a lost node) is replaced and the item
retried ``retries`` times; after that ``WorkerDied`` names the item. An exception raised by ``work``
is re-raised in the caller as itself, with a note naming the item and the worker's traceback; a
worker that fails to set up raises ``WorkerError``.
"""

from __future__ import annotations

import contextlib
import os
from collections import deque
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from typing import Any, TypeVar

from more.infra.dispatch import Dispatcher, WorkerDied, WorkerError, with_note

S = TypeVar("S")
T = TypeVar("T")
R = TypeVar("R")

EXECUTORS = ("local", "ray")
RAY_HINT = "executor=ray needs Ray: pip install -e '.[ray]' (or make setup)"


class FanoutError(ValueError):
    """A fan-out that is misconfigured: an unknown executor or ray option, a worker count below 1."""


@dataclass(frozen=True)
class RayConfig:
    """Where and how Ray runs (``conf/ray/*.yaml``).

    Attributes:
        address: None (or ``local``, the spelling a DVC parameter can carry) = start a local instance
            for this call; ``auto`` or ``ray://host:port`` = join a running cluster.
        num_cpus: CPUs each worker actor reserves (and, for a local instance, per worker started).
        log_to_driver: print the workers' stdout/stderr here (off: PyBullet's and tqdm's chatter
            would interleave with the caller's output; errors come back through the results anyway).
        runtime_env: Ray runtime environment for the workers (e.g. ``{"working_dir": "."}`` on a
            cluster whose nodes lack the project).
        namespace: Ray namespace of this job.
    """

    address: str | None = None
    num_cpus: float = 1.0
    log_to_driver: bool = False
    runtime_env: dict | None = None
    namespace: str | None = None

    @classmethod
    def of(cls, value: RayConfig | Mapping[str, Any] | None) -> RayConfig:
        """From a Hydra node or dict; unknown keys are an error, so a typo in a config is not ignored."""
        if value is None or isinstance(value, RayConfig):
            return value or cls()
        data = dict(value)
        known = {f.name for f in fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise FanoutError(f"unknown ray option(s) {unknown}; known: {sorted(known)}")
        if data.get("runtime_env") is not None:
            data["runtime_env"] = dict(data["runtime_env"])
        if data.get("address") == "local":
            data["address"] = None
        return cls(**data)


@dataclass(frozen=True)
class Fanout:
    """How to fan work out: ``executor`` (local | ray), ``workers`` and the ``ray`` settings.
    Kept apart from the settings of the work itself, so that the same outputs can be extended by a
    run on another backend."""

    executor: str = "local"
    workers: int = 1
    ray: RayConfig = field(default_factory=RayConfig)
    retries: int = 1

    def __post_init__(self) -> None:
        if self.executor not in EXECUTORS:
            raise FanoutError(f"executor must be one of {EXECUTORS}, got {self.executor!r}")
        if int(self.workers) < 1:
            raise FanoutError(f"workers must be >= 1, got {self.workers}")
        object.__setattr__(self, "ray", RayConfig.of(self.ray))

    def map(self, work: Callable[[S, T], R], items: Sequence[T], setup: Callable[..., S], setup_args: tuple = (),
            teardown: Callable[[S], None] | None = None,
            name: Callable[[T], str] = str) -> contextlib.closing[Iterator[tuple[T, R]]]:
        """``fan_out`` with these settings, as a context manager that stops the workers on exit."""
        return contextlib.closing(fan_out(work, items, setup, setup_args, teardown, name=name,
                                          workers=self.workers, executor=self.executor, ray=self.ray,
                                          retries=self.retries))


def fan_out(work: Callable[[S, T], R], items: Sequence[T], setup: Callable[..., S], setup_args: tuple = (),
            teardown: Callable[[S], None] | None = None, *, name: Callable[[T], str] = str, workers: int = 1,
            executor: str = "local", ray: RayConfig | Mapping[str, Any] | None = None,
            retries: int = 1) -> Iterator[tuple[T, R]]:
    """Yield ``(item, work(state, item))`` for every item as it finishes (module docstring).

    ``work``, ``setup`` and ``teardown`` must be importable module-level functions (they are sent to
    spawned processes by reference); ``setup_args`` and the items must pickle. ``name(item)`` names
    an item in errors. Close the generator (``contextlib.closing`` or ``Fanout.map``) when leaving
    the loop early: that stops the workers.
    """
    items = list(items)
    if executor not in EXECUTORS:
        raise FanoutError(f"executor must be one of {EXECUTORS}, got {executor!r}")
    if not items:
        return
    if executor == "ray":
        yield from _ray_map(work, items, setup, setup_args, teardown, name, int(workers), RayConfig.of(ray), retries)
    elif workers <= 1 or len(items) == 1:
        yield from _serial_map(work, items, setup, setup_args, teardown)
    else:
        yield from _local_map(work, items, setup, setup_args, teardown, name, min(int(workers), len(items)), retries)


# --- in this process -------------------------------------------------------------------------------

def _serial_map(work, items, setup, setup_args, teardown) -> Iterator[tuple[Any, Any]]:
    state = setup(*setup_args)
    try:
        for item in items:
            yield item, work(state, item)
    finally:
        if teardown is not None:
            teardown(state)


# --- local processes -------------------------------------------------------------------------------

def _local_map(work, items, setup, setup_args, teardown, name, workers, retries) -> Iterator[tuple[Any, Any]]:
    pool = Dispatcher(work, setup, lambda k: setup_args, teardown, workers=workers, retries=retries, name=name)
    try:
        for index, item in enumerate(items):
            pool.submit(index, item)
        while pool.pending:
            for index, result in pool.wait():
                yield items[index], result
    finally:
        pool.close()


# --- Ray -------------------------------------------------------------------------------------------

@contextlib.contextmanager
def ray_session(config: RayConfig | Mapping[str, Any] | None = None, workers: int = 1) -> Iterator[Any]:
    """Ray initialised for one fan-out, yielding the ``ray`` module. Reuses an already initialised
    Ray (a caller's session: left as it was); otherwise starts a local instance with
    ``workers * num_cpus`` CPUs (address None, shut down on exit) or joins ``address`` (disconnected
    on exit; the cluster keeps running)."""
    config = RayConfig.of(config)
    os.environ["RAY_USAGE_STATS_ENABLED"] = "0"  # before ray is imported: no usage report, ever
    try:
        import ray  # noqa: PLC0415 -- optional backend, and its import reads the variable above
    except ImportError as e:
        raise ImportError(f"{RAY_HINT} ({e})") from e

    if ray.is_initialized():
        yield ray
        return
    common = {"log_to_driver": config.log_to_driver, "runtime_env": config.runtime_env,
              "namespace": config.namespace}
    if config.address is None:
        ray.init(num_cpus=max(1, round(workers * config.num_cpus)), include_dashboard=False, **common)
    else:
        ray.init(address=config.address, **common)
    try:
        yield ray
    finally:
        ray.shutdown()


class _Actor:
    """One Ray worker: the state is built in the constructor, so once per actor."""

    def __init__(self, work, setup, setup_args, teardown) -> None:
        self._work, self._teardown = work, teardown
        self._state = setup(*setup_args)

    def run(self, item):
        return self._work(self._state, item)

    def close(self) -> None:
        if self._teardown is not None:
            self._teardown(self._state)
            self._teardown = None


def _ray_map(work, items, setup, setup_args, teardown, name, workers, config, retries) -> Iterator[tuple[Any, Any]]:
    with ray_session(config, workers) as ray:
        from ray.exceptions import RayActorError, RayTaskError  # noqa: PLC0415

        remote = ray.remote(num_cpus=config.num_cpus, max_restarts=0, max_task_retries=0)(_Actor)
        args = ray.put(setup_args)  # stored once, shared by every actor (a top-level ref arrives resolved)

        def start():
            return remote.remote(work, setup, args, teardown)

        queue = deque(enumerate(items))
        tries = [0] * len(items)
        actors = [start() for _ in range(min(workers, len(items)))]
        running: dict[Any, tuple[int, tuple[int, Any]]] = {}  # result ref -> (actor slot, job)
        idle = list(range(len(actors)))
        try:
            while queue or running:
                while idle and queue:
                    slot, job = idle.pop(), queue.popleft()
                    running[actors[slot].run.remote(job[1])] = (slot, job)
                done, _ = ray.wait(list(running), num_returns=1)
                ref = done[0]
                slot, (index, item) = running.pop(ref)
                try:
                    result = ray.get(ref)
                except RayTaskError as e:
                    cause = getattr(e, "cause", None)
                    if isinstance(cause, BaseException):
                        raise with_note(cause, f"in work item {name(item)} (Ray actor); worker traceback:\n"
                                                f"{e}") from None
                    raise WorkerError(f"work item {name(item)} failed in a Ray actor:\n{e}") from None
                except RayActorError as e:
                    if getattr(e, "actor_init_failed", False):
                        raise WorkerError(f"a worker failed to set up (before work item {name(item)}):\n{e}") from None
                    tries[index] += 1
                    if tries[index] > retries:
                        raise WorkerDied(f"work item {name(item)}: its Ray actor died while running it, "
                                         f"{tries[index]} time(s); nothing of it was kept ({e})", name(item)) from None
                    queue.appendleft((index, item))
                    actors[slot] = start()
                    idle.append(slot)
                    continue
                idle.append(slot)
                yield item, result
        finally:
            closing = []
            for slot, actor in enumerate(actors):
                if all(s != slot for s, _ in running.values()):
                    closing.append(actor.close.remote())
            with contextlib.suppress(Exception):
                ray.wait(closing, num_returns=len(closing), timeout=10)
            for actor in actors:
                with contextlib.suppress(Exception):
                    ray.kill(actor)


__all__ = ["EXECUTORS", "RAY_HINT", "Fanout", "FanoutError", "RayConfig", "fan_out", "ray_session"]
