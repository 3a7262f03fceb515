"""What the two training data sets (grasp trials, push trees) share at their boundary with the disk:
the error that names the file, and the rule that a folder is only extended under the settings and
seed it was begun with (its ``manifest.json`` keeps their digest)."""

from __future__ import annotations

import json
from pathlib import Path


class DatasetError(ValueError):
    """A shard or dataset folder that cannot be read, or would be mixed; the message names the file."""


def check_manifest(folder: str | Path, config: str, seed: int) -> None:
    """Refuse a folder whose ``manifest.json`` was written under another settings digest or seed."""
    path = Path(folder) / "manifest.json"
    if path.is_file():
        old = json.loads(path.read_text())
        if old.get("config") != config or old.get("seed") != seed:
            raise DatasetError(f"{path}: collected with other settings or seed ({old.get('config')}, "
                               f"seed {old.get('seed')}; now {config}, seed {seed}); use a new folder")
