"""PyBullet import and client creation.

``import pybullet`` prints a build banner to file descriptor 1, which would corrupt CSV or piped
output (docs/DESIGN.md §3), so the import happens with fd 1 redirected.
"""

from __future__ import annotations

import contextlib
import os
import sys


@contextlib.contextmanager
def _stdout_silenced():
    sys.stdout.flush()
    saved = os.dup(1)
    try:
        with open(os.devnull, "w") as devnull:
            os.dup2(devnull.fileno(), 1)
            yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def _import_pybullet():
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with _stdout_silenced():
        import pybullet  # noqa: PLC0415
    return pybullet


p = _import_pybullet()


def connect(gui: bool = False) -> int:
    """Open a new physics client (DIRECT unless ``gui``) and return its id."""
    with _stdout_silenced():
        cid = p.connect(p.GUI if gui else p.DIRECT)
    if cid < 0:
        raise RuntimeError("PyBullet could not open a physics client")
    return cid
