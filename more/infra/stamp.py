"""Stamps: what produced a result, as a digest. A resumable output (a dataset folder, a resume log, a
trained model) keeps the stamp of the work that made it and is only extended or reused under the
same one.

A stamp holds the work's ``config`` (plain data: the resolved settings that say *how* it is done,
never where it is written nor how it is spread over workers), the digests of the ``inputs`` files
it reads (a model's weights, say, which a path in the config cannot stand for) and, for results,
the version of the project's own code.
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from typing import Any


def digest(value: Any) -> str:
    """Short SHA-1 of JSON-serialisable ``value`` (keys sorted, unknown objects by ``str``)."""
    return hashlib.sha1(json.dumps(value, sort_keys=True, default=str).encode()).hexdigest()[:12]


def file_digest(path: str | os.PathLike[str]) -> str:
    """Short SHA-1 of a file's bytes."""
    h = hashlib.sha1()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()[:12]


def stamp(config: Mapping[str, Any], inputs: Mapping[str, str | os.PathLike[str]] | None = None,
          drop: Sequence[str] = (), code: bool = False) -> dict[str, Any]:
    """``{"config": config without the dotted keys in drop, "inputs": {name: file digest}}``, plus
    ``"code": code_version()`` with ``code``; a key to drop that is absent is ignored.
    ``digest(stamp(...))`` is what outputs are compared by."""
    config = copy.deepcopy(dict(config))
    for dotted in drop:
        *parents, last = dotted.split(".")
        node: Any = config
        for key in parents:
            node = node.get(key) if isinstance(node, Mapping) else None
        if isinstance(node, dict):
            node.pop(last, None)
    out = {"config": config, "inputs": {name: file_digest(path) for name, path in sorted((inputs or {}).items())}}
    if code:
        out["code"] = code_version()
    return out


PROJECT = Path(__file__).resolve().parents[2]
"""The project root (the folder holding ``more/`` and ``pipelines/``)."""


@cache
def code_version(root: Path = PROJECT, packages: tuple[str, ...] = ("more", "pipelines")) -> str:
    """Digest of the project's own source: every ``*.py`` under ``packages``, by path and content, so
    that an edit to any of them gives another version (computed once per process)."""
    h = hashlib.sha1()
    for path in sorted(p for pkg in packages for p in (root / pkg).rglob("*.py")):
        h.update(str(path.relative_to(root)).encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()[:12]


def differences(old: Any, new: Any, where: str = "") -> list[str]:
    """Where two stamps differ, as ``dotted.key: old -> new`` lines (``-`` for an absent key)."""
    if isinstance(old, Mapping) and isinstance(new, Mapping):
        out = []
        for key in sorted(set(old) | set(new), key=str):
            sub = f"{where}.{key}" if where else str(key)
            if key not in old or key not in new:
                out.append(f"{sub}: {old.get(key, '-')!r} -> {new.get(key, '-')!r}")
            else:
                out += differences(old[key], new[key], sub)
        return out
    return [] if old == new else [f"{where or 'stamp'}: {old!r} -> {new!r}"]
