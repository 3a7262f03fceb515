"""The push dataset: search trees stored as transition records (docs/REFERENCE.md §10 "Data").

A dataset folder holds one *shard* per (arrangement, switch, trial): the episode MCTS played on that
case with that target, every search tree of it dumped. A shard is a folder

* ``records.parquet``: one row per tree edge (parent state -> child state) of every node with
  children, breadth first: ``decision`` (search index in the episode), ``parent``, ``child`` (image
  indices), ``depth`` (of the parent, root 0), the push ``r0 c0 r1 c1`` (heightmap pixels; the end may
  lie off the image), ``label`` (the best return seen from the child, [0, 1.2]), ``visits`` (the
  child's N), ``reward`` (the child's own reward); a push the search pruned as off the table or as
  changing nothing (``REJECTED_FAULTS``) is a record too, ``child`` -1, label 0, ``REJECTED_VISITS``
  visits: the PPN learns that it is bad instead of never seeing it;
* ``images.npz`` (compressed): ``target`` and ``objects``, ``[n, 224, 224]`` uint8 state images
  (``more.learning.ppn.labels.state_images``), indexed by ``parent`` / ``child``;
* ``meta.json``: the shard's identity, seed, counts and episode outcome.

It is written under a temporary name and renamed, so a killed collection leaves whole shards only.
``manifest.json`` lists the shards with their counts and the collection settings' digest; it holds
no timings, so the same collection gives the same manifest.
"""

from __future__ import annotations

import io
import json
import zipfile
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from more.infra.atomic import atomic_dir, write_json
from more.infra.stamp import digest
from more.learning.datasets import DatasetError, check_manifest
from more.learning.ppn.labels import state_images
from more.search.types import Node
from more.world.observation import Observation

REJECTED_FAULTS = ("target_off_table", "block_off_table", "no_change")
"""Pushes the search pruned that are stored as labelled bad pushes (label 0): the push rule's
off-table verdicts and pushes that change nothing. A push refused at its start is left to the
labels' collision rule; a repeat of an earlier state is bad only within its episode."""
REJECTED_CHILD = -1
"""The ``child`` image index of a rejected push's record: it reached no state."""
REJECTED_VISITS = 10
"""The visit count (the label's weight, ``labels.label_maps``) of a rejected push's record: as sure
as a child the search visited 10 times, since the simulator itself judged it."""
RECORD_COLUMNS = ("decision", "parent", "child", "depth", "r0", "c0", "r1", "c1", "label", "visits", "reward")
_DTYPES = {"decision": "int32", "parent": "int32", "child": "int32", "depth": "int8", "r0": "int16", "c0": "int16",
           "r1": "int16", "c1": "int16", "label": "float32", "visits": "int32", "reward": "float32"}


@dataclass
class ShardWriter:
    """Accumulates the trees of one episode; ``write`` stores them as a shard."""

    records: list[dict] = field(default_factory=list)
    targets: list[np.ndarray] = field(default_factory=list)
    objects: list[np.ndarray] = field(default_factory=list)
    decisions: int = 0

    def _image(self, obs: Observation, seen: dict[int, int], node: Node) -> int:
        key = id(node)
        if key not in seen:
            seen[key] = len(self.objects)
            target, objects = state_images(obs)
            self.targets.append(target)
            self.objects.append(objects)
        return seen[key]

    def add_tree(self, root: Node) -> int:
        """Append every edge below a node with children (breadth first); returns the records added."""
        seen: dict[int, int] = {}
        before = len(self.records)
        for node in root.iter_nodes():
            rejected = [a for a, fault in node.pruned.items() if fault in REJECTED_FAULTS]
            if not node.children and not rejected:
                continue
            parent = self._image(node.step.observation, seen, node)
            for child in node.children.values():
                a = child.action
                self.records.append({
                    "decision": self.decisions, "parent": parent,
                    "child": self._image(child.step.observation, seen, child), "depth": node.depth,
                    "r0": a.start[0], "c0": a.start[1], "r1": a.end[0], "c1": a.end[1],
                    "label": child.best_return, "visits": child.visits, "reward": child.step.reward})
            for a in rejected:
                self.records.append({
                    "decision": self.decisions, "parent": parent, "child": REJECTED_CHILD, "depth": node.depth,
                    "r0": a.start[0], "c0": a.start[1], "r1": a.end[0], "c1": a.end[1],
                    "label": 0.0, "visits": REJECTED_VISITS, "reward": 0.0})
        self.decisions += 1
        return len(self.records) - before

    def table(self) -> pd.DataFrame:
        frame = pd.DataFrame(self.records, columns=list(RECORD_COLUMNS))
        return frame.astype(_DTYPES)

    def files(self, meta: dict) -> dict[str, bytes]:
        """The shard's files as bytes, so a worker on another machine can hand them to the process
        that owns the dataset folder (``write_shard_files``)."""
        empty = np.zeros((0, 224, 224), np.uint8)
        records, images = io.BytesIO(), io.BytesIO()
        self.table().to_parquet(records, index=False)
        np.savez_compressed(images, target=np.stack(self.targets) if self.targets else empty,
                            objects=np.stack(self.objects) if self.objects else empty)
        full = {**meta, "decisions": self.decisions, "records": len(self.records), "images": len(self.objects)}
        return {"records.parquet": records.getvalue(), "images.npz": images.getvalue(),
                "meta.json": (json.dumps(full, indent=2) + "\n").encode()}

    def write(self, path: Path, meta: dict) -> None:
        """Atomically create shard folder ``path`` (``write_shard_files``)."""
        write_shard_files(path, self.files(meta))


def write_shard_files(path: Path, files: dict[str, bytes]) -> None:
    """Create shard folder ``path`` holding ``files`` atomically (``more.infra.atomic.atomic_dir``), so a
    killed writer leaves whole shards only; a stale copy (same seed: same content) is replaced whole."""
    with atomic_dir(path) as tmp:
        for name, data in files.items():
            (tmp / name).write_bytes(data)


@dataclass(frozen=True)
class Shard:
    """One shard in memory: ``records`` (``RECORD_COLUMNS``), ``target`` / ``objects`` ``[n, 224, 224]``."""

    name: str
    meta: dict
    records: pd.DataFrame
    target: np.ndarray
    objects: np.ndarray


def is_shard(path: Path) -> bool:
    return path.is_dir() and not path.name.startswith(".") and (path / "meta.json").is_file()


def read_shard(path: str | Path) -> Shard:
    """A shard's contents; ``DatasetError`` naming the file when it is corrupt or inconsistent."""
    path = Path(path)
    try:
        meta = json.loads((path / "meta.json").read_text())
        records = pd.read_parquet(path / "records.parquet")
        with np.load(path / "images.npz") as z:
            target, objects = z["target"], z["objects"]
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise DatasetError(f"{path}: corrupt or incomplete push shard ({type(e).__name__}: {e})") from None
    missing = [c for c in RECORD_COLUMNS if c not in records.columns]
    if missing:
        raise DatasetError(f"{path / 'records.parquet'}: missing columns {missing}")
    n = len(objects)
    if len(target) != n or len(records) != meta.get("records") or n != meta.get("images"):
        raise DatasetError(f"{path}: counts disagree with meta.json")
    index = records["parent"].to_numpy()
    children = records["child"].to_numpy()
    index = np.concatenate([index, children[children != REJECTED_CHILD]])
    if len(index) and (index.max() >= n or index.min() < 0):
        raise DatasetError(f"{path / 'records.parquet'}: image index outside 0..{n - 1}")
    return Shard(path.name, meta, records, target, objects)


def shard_paths(folder: str | Path) -> list[Path]:
    """Complete shards of a dataset folder, sorted by name."""
    folder = Path(folder)
    return sorted(p for p in folder.iterdir() if is_shard(p)) if folder.is_dir() else []


def iter_shards(folder: str | Path) -> Iterator[Shard]:
    """Every shard of a dataset folder; ``DatasetError`` when there is none."""
    paths = shard_paths(folder)
    if not paths:
        raise DatasetError(f"{folder}: no push shards (run python -m pipelines.collect_push)")
    for p in paths:
        yield read_shard(p)


def write_manifest(folder: str | Path, settings: dict, seed: int) -> dict:
    """``manifest.json`` from the shards present: settings digest, seed, per-shard and total counts."""
    folder = Path(folder)
    shards = {}
    for p in shard_paths(folder):
        m = json.loads((p / "meta.json").read_text())
        shards[p.name] = {k: m[k] for k in ("records", "images", "decisions", "completed")}
    manifest = {"config": digest(settings), "seed": seed, "settings": settings, "shards": len(shards),
                "records": sum(s["records"] for s in shards.values()),
                "images": sum(s["images"] for s in shards.values()),
                "decisions": sum(s["decisions"] for s in shards.values()), "per_shard": shards}
    write_json(folder / "manifest.json", manifest)
    return manifest


def check_folder(folder: str | Path, settings: dict, seed: int) -> None:
    """Refuse to add shards to a folder collected with other settings or seed."""
    check_manifest(folder, digest(settings), seed)
