"""Spawned worker processes that each hold one job at a time: the one dispatcher behind the local
fan-out (``more.infra.fanout``) and the planning pool (``more.planning.pool``).

Every worker runs ``setup(*setup_args(k))`` once (``k`` its index), then ``work(state, message)`` for
each job it is sent, then ``teardown(state)``. Jobs are submitted by key and queued; a free worker
takes the oldest. ``wait`` blocks on the workers' pipes and process sentinels together, so a worker
that dies (a segfault, the OOM killer) is seen at once, never through a timeout: it is replaced and
its job goes back to the front of the queue, up to ``retries`` times per job, then ``WorkerDied``
names the job. Holding one job per worker is what makes the dead job known (a
``ProcessPoolExecutor`` breaks every pending future instead). An exception raised by ``work`` comes
back as itself, with a note naming the job and the worker's traceback; a failed ``setup`` raises
``WorkerError``. After any error, workers that still hold a job are replaced and the queue is
emptied, so a later caller never receives an answer meant for a failed one.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import traceback
from collections import deque
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait
from typing import Any


class WorkerError(RuntimeError):
    """A worker could not do its job: it failed to set up, or died while running one."""


class WorkerDied(WorkerError):
    """A worker process (or Ray actor) died while running the job named ``name``, after the retries."""

    def __init__(self, message: str, name: str) -> None:
        super().__init__(message)
        self.name = name


def with_note(exc: BaseException, text: str) -> BaseException:
    """``exc`` with ``text`` added to its notes (shown under its traceback)."""
    exc.add_note(text)
    return exc


def _process_main(conn: Connection, work, setup, setup_args, teardown) -> None:
    """A worker process: set up, then answer every ``(key, message)`` until ``None``."""
    try:
        state = setup(*setup_args)
    except BaseException as e:  # noqa: BLE001 -- reported to the dispatcher, which raises
        conn.send(("setup_error", None, f"{type(e).__name__}: {e}\n{traceback.format_exc()}"))
        return
    try:
        while True:
            msg = conn.recv()
            if msg is None:
                return
            key, message = msg
            try:
                result = work(state, message)
            except Exception as e:  # noqa: BLE001 -- re-raised by the dispatcher
                tb = traceback.format_exc()
                try:
                    conn.send(("error", key, (e, tb)))
                except Exception:  # noqa: BLE001 -- the exception does not pickle
                    conn.send(("error", key, (RuntimeError(f"{type(e).__name__}: {e}"), tb)))
                continue
            conn.send(("ok", key, result))
    except (EOFError, BrokenPipeError, KeyboardInterrupt):
        return  # the dispatcher went away
    finally:
        if teardown is not None:
            teardown(state)


@dataclass
class Process:
    """A worker process and the dispatcher's end of its pipe; ``job`` is the (key, payload) it holds."""

    proc: Any
    conn: Connection
    job: tuple[Hashable, Any] | None = None


def start_process(work, setup, setup_args: tuple = (), teardown=None) -> Process:
    """One spawned worker (``work``, ``setup`` and ``teardown`` must be importable module-level
    functions, ``setup_args`` must pickle)."""
    ctx = mp.get_context("spawn")  # PyBullet clients and torch threads do not survive a fork
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_process_main, args=(child, work, setup, setup_args, teardown), daemon=True)
    proc.start()
    child.close()
    return Process(proc, parent)


def stop_processes(processes: list[Process]) -> None:
    """Let idle workers tear down, end busy ones; never waits on a hung process for long (the only
    waits are these bounded teardown graces)."""
    for w in processes:
        with contextlib.suppress(OSError, BrokenPipeError):
            if w.job is None:
                w.conn.send(None)
    for w in processes:
        w.proc.join(10 if w.job is None else 0)
        if w.proc.is_alive():
            w.proc.terminate()
            w.proc.join(5)
        if w.proc.is_alive():
            w.proc.kill()
            w.proc.join()
        w.conn.close()


class Dispatcher:
    """``workers`` spawned processes running jobs by key (see the module docstring).

    Args:
        work, setup, teardown: the worker's functions. setup_args: ``k -> setup's arguments`` for
            worker ``k`` (a worker restarted in slot ``k`` gets the same).
        workers: process count. retries: deaths tolerated per job.
        name: ``payload -> str``, how errors name a job. what: what a job is called in errors.
        message: ``(k, payload) -> what worker k is sent`` (default: the payload), called as it is sent.
        receive: ``(k, answer) -> result``, called as worker k's answer arrives, before it is sent
            anything else (default: the answer).
        restarted: ``k -> None``, called when slot ``k`` gets a fresh process.
    """

    def __init__(self, work: Callable, setup: Callable, setup_args: Callable[[int], tuple],
                 teardown: Callable | None = None, *, workers: int, retries: int = 1,
                 name: Callable[[Any], str] = str, what: str = "work item",
                 message: Callable[[int, Any], Any] | None = None, receive: Callable[[int, Any], Any] | None = None,
                 restarted: Callable[[int], None] | None = None) -> None:
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self._spec = (work, setup, teardown)
        self._setup_args, self._name, self._what = setup_args, name, what
        self._message = message or (lambda k, payload: payload)
        self._receive = receive or (lambda k, answer: answer)
        self._restarted = restarted or (lambda k: None)
        self.retries = int(retries)
        self.restarts = 0
        self._queue: deque[tuple[Hashable, Any]] = deque()
        self._tries: dict[Hashable, int] = {}
        self._dropped: set[Hashable] = set()
        self.processes = [self._start(k) for k in range(workers)]

    def _start(self, k: int) -> Process:
        work, setup, teardown = self._spec
        return start_process(work, setup, self._setup_args(k), teardown)

    def _replace(self, k: int) -> None:
        stop_processes([self.processes[k]])
        self.processes[k] = self._start(k)
        self.restarts += 1
        self._restarted(k)

    @property
    def pending(self) -> bool:
        """Jobs queued or running."""
        return bool(self._queue) or any(w.job is not None for w in self.processes)

    def holds(self, key: Hashable) -> bool:
        """``key`` is queued or running and not cancelled."""
        return key not in self._dropped and (any(k == key for k, _ in self._queue)
                                             or any(w.job is not None and w.job[0] == key for w in self.processes))

    def submit(self, key: Hashable, payload: Any) -> None:
        """Queue a job; it is sent at once when a worker is free."""
        if not self.processes:
            raise WorkerError(f"the dispatcher is closed ({self._what} {self._name(payload)})")
        self._queue.append((key, payload))
        self._send()

    def cancel(self, key: Hashable) -> None:
        """Forget a job: a queued one is never sent, a running one's answer is dropped on arrival."""
        queued = [q for q in self._queue if q[0] == key]
        for q in queued:
            self._queue.remove(q)
        if not queued and any(w.job is not None and w.job[0] == key for w in self.processes):
            self._dropped.add(key)

    def _send(self) -> None:
        for k, w in enumerate(self.processes):
            if self._queue and w.job is None:
                w.job = self._queue.popleft()
                with contextlib.suppress(BrokenPipeError, ConnectionResetError, OSError):
                    w.conn.send((w.job[0], self._message(k, w.job[1])))  # found dead instead: see wait

    def wait(self) -> list[tuple[Hashable, Any]]:
        """Block until at least one running job ends or its worker dies; the ``(key, result)`` of every
        job that ended (cancelled ones left out; possibly none, when a worker died and its job was
        queued again)."""
        try:
            return self._wait()
        except BaseException:
            self._reset()
            raise

    def _wait(self) -> list[tuple[Hashable, Any]]:
        self._send()
        busy = [w for w in self.processes if w.job is not None]
        if not busy:
            raise WorkerError(f"nothing to wait for: no {self._what} is queued or running")
        ready = set(wait([w.conn for w in busy] + [w.proc.sentinel for w in busy]))
        done = []
        for k, w in enumerate(self.processes):
            if w.job is None or not (w.conn in ready or w.proc.sentinel in ready):
                continue
            answer = None
            with contextlib.suppress(EOFError, ConnectionResetError, OSError):
                if w.conn.poll():
                    answer = w.conn.recv()
            key, payload = w.job
            if answer is None:  # died: the job goes to a fresh worker, first in line
                self._tries[key] = self._tries.get(key, 0) + 1
                w.proc.join(5)  # its pipe closed first: let it be reaped for its exit code (bounded)
                pid, code = w.proc.pid, w.proc.exitcode
                self._replace(k)
                if self._tries[key] > self.retries:
                    name = self._name(payload)
                    raise WorkerDied(f"{self._what} {name}: worker process {pid} died (exit code {code}) while "
                                     f"running it, {self._tries[key]} time(s); {self.retries} retries allowed; "
                                     f"nothing of it was kept", name)
                self._queue.appendleft((key, payload))
                continue
            w.job = None
            kind, _, body = answer
            if kind == "setup_error":
                raise WorkerError(f"a worker failed to set up (before {self._what} {self._name(payload)}):\n{body}")
            if kind == "error":
                exc, tb = body
                raise with_note(exc, f"in {self._what} {self._name(payload)} (worker process {w.proc.pid}); "
                                     f"worker traceback:\n{tb}")
            self._tries.pop(key, None)
            if key in self._dropped:
                self._dropped.discard(key)
                continue
            done.append((key, self._receive(k, body)))
        return done

    def _reset(self) -> None:
        for k, w in enumerate(self.processes):
            if w.job is not None:
                self._replace(k)
        self._queue.clear()
        self._dropped.clear()
        self._tries.clear()

    def close(self) -> None:
        """Stop every worker."""
        stop_processes(self.processes)
        self.processes = []


__all__ = ["Dispatcher", "Process", "WorkerDied", "WorkerError", "start_process", "stop_processes", "with_note"]
