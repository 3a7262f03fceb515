"""Stamps: what produced a result, as a digest. A resumable output (a dataset folder, a resume log, a
trained model) keeps the stamp of the work that made it and is only extended or reused under the
same one.

A stamp holds the work's ``config`` (plain data: the resolved settings that say *how* it is done,
never where it is written nor how it is spread over workers) and the digests of the ``inputs``
files it reads (a model's weights, say, which a path in the config cannot stand for).
"""

from __future__ import annotations

import copy
import hashlib
import json
import os
from collections.abc import Mapping, Sequence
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
          drop: Sequence[str] = ()) -> dict[str, Any]:
    """``{"config": config without the dotted keys in drop, "inputs": {name: file digest}}``; a key
    to drop that is absent is ignored. ``digest(stamp(...))`` is what outputs are compared by."""
    config = copy.deepcopy(dict(config))
    for dotted in drop:
        *parents, last = dotted.split(".")
        node: Any = config
        for key in parents:
            node = node.get(key) if isinstance(node, Mapping) else None
        if isinstance(node, dict):
            node.pop(last, None)
    return {"config": config, "inputs": {name: file_digest(path) for name, path in sorted((inputs or {}).items())}}
