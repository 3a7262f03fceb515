"""Drop from ``dvc.lock`` the entries of stages ``dvc.yaml`` no longer has (``make prune-lock``).

DVC rewrites the entries of the stages it runs and keeps the others, so a stage removed from
``dvc.yaml`` (or a ``foreach`` item a profile no longer lists) stays in the lock forever. The stages
are ``dvc stage list``'s, run in this project's environment.

    python tools/prune_lock.py [dvc.lock]
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml


def prune(lock: Path) -> list[str]:
    """Remove the stale entries from ``lock``; returns their names."""
    listed = set(subprocess.run(["dvc", "stage", "list", "--name-only"], cwd=lock.parent, capture_output=True,
                                text=True, check=True).stdout.split())
    data = yaml.safe_load(lock.read_text())
    stale = sorted(set(data["stages"]) - listed)
    if stale:
        data["stages"] = {k: v for k, v in data["stages"].items() if k in listed}
        lock.write_text(yaml.safe_dump(data, sort_keys=False, width=120))
    return stale


if __name__ == "__main__":
    gone = prune(Path(sys.argv[1] if len(sys.argv) > 1 else "dvc.lock").resolve())
    print(f"dvc.lock: {len(gone)} stale entries removed" + (f" ({', '.join(gone)})" if gone else ""))
