"""Resume logs that never mix runs: an append-only JSON-lines file whose first line is the stamp of
the run that wrote it (``more.infra.stamp``). A run resumes a log only under the same stamp; a log of
other settings, inputs or code fails with ``ResumeError`` naming the folder and what differs, or,
told not to resume, is moved aside (``<name>.<its digest>.jsonl``, never deleted) and a new one begun.

A row is one line, flushed as it is written, so a killed run loses at most the row being written; a
line cut short by the kill is skipped when the log is read again.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from more.infra.stamp import differences, digest


class ResumeError(ValueError):
    """A resume log written by a run of other settings; the message names the log and the differences."""


class ResumeLog:
    """One stamped log, open for appending (``open_log``). ``rows`` are the rows already in it."""

    def __init__(self, path: Path, stamp: Any, rows: list[dict]) -> None:
        self.path, self.stamp, self.rows = path, stamp, rows
        self._sink = path.open("a")

    def append(self, row: dict) -> None:
        self._sink.write(json.dumps(row) + "\n")
        self._sink.flush()

    def close(self) -> None:
        self._sink.close()

    def __enter__(self) -> ResumeLog:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _lines(path: Path) -> Iterator[dict]:
    for line in path.read_text().splitlines():
        try:
            yield json.loads(line)
        except json.JSONDecodeError:
            continue  # a line cut short by a kill: that row is played again


def read_rows(path: str | os.PathLike[str]) -> list[dict]:
    """The rows of a stamped log (its header left out, cut-short lines skipped)."""
    return [r for r in _lines(Path(path)) if set(r) != {"stamp", "settings"}]


def read_header(path: Path) -> dict | None:
    """The log's header (``{"stamp": digest, "settings": stamp}``), None for a log without one."""
    with path.open() as f:
        first = f.readline()
    try:
        head = json.loads(first)
    except json.JSONDecodeError:
        return None
    return head if isinstance(head, dict) and set(head) == {"stamp", "settings"} else None


def open_log(path: str | os.PathLike[str], stamp: Any, resume: bool = True) -> ResumeLog:
    """The log at ``path`` for a run stamped ``stamp``: its rows when it was written under the same
    stamp; a new log when there is none, or when ``resume`` is False (the old one moved aside);
    ``ResumeError`` when it holds another run and ``resume`` is True."""
    path = Path(path)
    key = digest(stamp)
    if path.is_file() and path.stat().st_size:
        head = read_header(path)
        if head is not None and head["stamp"] == key and resume:
            return ResumeLog(path, stamp, read_rows(path))
        old = "unstamped" if head is None else head["stamp"]
        if resume:
            what = ("was written without a stamp (by an older version)" if head is None else
                    "was written by a run of other settings:\n  " + "\n  ".join(
                        differences(head["settings"], json.loads(json.dumps(stamp, default=str)))[:20]))
            raise ResumeError(f"{path.parent}: {path.name} {what}\nNot a single row of it is reused. Write to a "
                              f"fresh folder instead (out=runs/manual/<a new name>: where hand runs go), or rerun "
                              f"with resume=false to start afresh in this one (the old log is kept as "
                              f"{path.stem}.{old}.jsonl), but only if it is no DVC stage's output: those "
                              f"(runs/evaluate/, runs/real_eval/, runs/ablate/, runs/lifelong/) are `dvc repro`'s "
                              f"to rewrite, and a run of other settings there leaves `dvc status` changed")
        os.replace(path, path.with_name(f"{path.stem}.{old}{path.suffix}"))
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w") as f:
        f.write(json.dumps({"stamp": key, "settings": stamp}, default=str) + "\n")
    return ResumeLog(path, stamp, [])
