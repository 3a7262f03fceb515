"""Atomic writes: every file and folder the project writes appears whole or not at all, so a killed
run never leaves half a file that a resumed run, DVC or the report would read.

Each write goes to a temporary sibling, ``.<name>.<random>.tmp`` in the same folder (one scheme, so
``STALE`` finds what a killed writer left), and is renamed over the target.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    import pandas as pd

STALE = ".*.tmp"
"""Glob of the temporaries a killed writer leaves in a folder."""


def atomic_write(path: str | os.PathLike[str], write: Callable[[Path], object]) -> Path:
    """``write(tmp)`` fills a temporary sibling of ``path``, which then replaces ``path``; returns ``path``."""
    path = Path(path)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    tmp = Path(name)
    try:
        write(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files; these are ordinary data
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_bytes(path: str | os.PathLike[str], data: bytes) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_bytes(data))


def write_text(path: str | os.PathLike[str], text: str) -> Path:
    return atomic_write(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


def plain(value: Any) -> Any:
    """``value`` as plain JSON data: numpy scalars as Python numbers, NaN and infinities as None,
    tuples as lists, anything else unknown as its ``str``."""
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    if hasattr(value, "item") and callable(value.item) and not isinstance(value, str | bytes):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return str(value)


def write_json(path: str | os.PathLike[str], value: Any) -> Path:
    """``value`` (made ``plain``) as indented JSON with a final newline."""
    return write_text(path, json.dumps(plain(value), indent=2) + "\n")


def write_csv(path: str | os.PathLike[str], table: pd.DataFrame) -> Path:
    """``table`` as CSV without its index."""
    return atomic_write(path, lambda tmp: table.to_csv(tmp, index=False))


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike[str]) -> Iterator[Path]:
    """A temporary sibling folder to fill; on leaving the block it replaces ``path`` whole (an
    existing ``path`` is removed first), on an error it is removed."""
    path = Path(path)
    tmp = Path(tempfile.mkdtemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp"))
    try:
        yield tmp
        os.chmod(tmp, 0o755)
        if path.exists():
            shutil.rmtree(path)
        os.rename(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def remove_stale(folder: str | os.PathLike[str]) -> None:
    """Delete the temporaries (files and folders) a killed writer left in ``folder``."""
    for stale in Path(folder).glob(STALE):
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            stale.unlink(missing_ok=True)
