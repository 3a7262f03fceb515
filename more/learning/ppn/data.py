"""Push datasets in memory and their training batches (``more.learning.ppn.train``).

A dataset folder (``more.learning.ppn.store``) holds MCTS trees: one record per expanded child
(parent state, push, label, visits). For the paper's push-frame network one record is one input (the
parent state in the push's frame) and its label and weight maps (``labels.label_maps``); for the
per-state network one tree node is one input (the parent state in the world frame) and every child
record's maps carried into that frame (``labels.world_label_maps``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from more.learning.datasets import DatasetError
from more.learning.ppn.labels import (
    PushGeometry,
    label_maps,
    ppn_input,
    state_input,
    symmetric_push,
    symmetry,
    world_label_maps,
)
from more.learning.ppn.store import REJECTED_CHILD, iter_shards


@dataclass
class PushData:
    """A dataset folder in memory: ``records`` (every shard's rows, image indices made global, plus
    ``shard``, ``arrangement`` and ``root`` = (shard, decision) id) and the stacked state images."""

    records: pd.DataFrame
    target: np.ndarray
    objects: np.ndarray

    @classmethod
    def load(cls, folder: str | Path | Sequence[str | Path]) -> PushData:
        """One dataset folder, or the union of several (the lifelong loop's rounds, ``more.evaluation.lifelong``):
        with more than one, ``shard`` is ``<folder>/<shard name>`` so shards of different folders
        never merge, while ``arrangement`` keeps its name (the split stays by arrangement)."""
        folders = data_folders(folder)
        frames, targets, objects, offset = [], [], [], 0
        for f in folders:
            for shard in iter_shards(f):
                r = shard.records.copy()
                r["parent"] += offset
                r["child"] = r["child"].where(r["child"] == REJECTED_CHILD, r["child"] + offset)
                r["shard"] = f"{Path(f).as_posix()}/{shard.name}" if len(folders) > 1 else shard.name
                r["arrangement"] = shard.meta["arrangement"]
                frames.append(r)
                targets.append(shard.target)
                objects.append(shard.objects)
                offset += len(shard.objects)
        records = pd.concat(frames, ignore_index=True)
        records["root"] = records["shard"] + "/" + records["decision"].astype(str)
        return cls(records, np.concatenate(targets), np.concatenate(objects))

    @cached_property
    def _columns(self) -> dict[str, np.ndarray]:
        """The columns a training batch reads, as arrays: a pandas row lookup per record cost a
        tenth of a batch's time."""
        return {k: self.records[k].to_numpy() for k in ("parent", "r0", "c0", "r1", "c1", "label", "visits")}

    def split(self, val_every: int, data_ratio: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
        """Row indices (train, val) split by arrangement (see ``PPNTrainConfig``)."""
        names = sorted(self.records["arrangement"].unique())
        val = {n for i, n in enumerate(names) if i % val_every == 0}
        train = [n for n in names if n not in val]
        if not 0 < data_ratio <= 1:
            raise ValueError(f"data_ratio must be in (0, 1], got {data_ratio}")
        step = max(1, round(1 / data_ratio))
        kept = {n for i, n in enumerate(train) if i % step == 0}
        arr = self.records["arrangement"]
        return np.flatnonzero(arr.isin(kept).to_numpy()), np.flatnonzero(arr.isin(val).to_numpy())

    def batch(self, rows: np.ndarray, input_size: int,
              mirror: np.ndarray | None = None) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """Inputs ``[B, 2, s, s]``, targets and weights ``[B, 320, 320]`` of records ``rows``; where
        ``mirror`` (bool ``[B]``) is set, all three are flipped across the push axis (rows)."""
        xs, ts, ws = [], [], []
        col = self._columns
        for k, i in enumerate(rows):
            g = PushGeometry(int(col["r0"][i]), int(col["c0"][i]), int(col["r1"][i]), int(col["c1"][i]))
            p = int(col["parent"][i])
            xs.append(ppn_input(self.target[p], self.objects[p], [g], input_size)[0])
            t, w = label_maps(self.objects[p], g, float(col["label"][i]), int(col["visits"][i]))
            if mirror is not None and mirror[k]:
                xs[-1], t, w = xs[-1][:, ::-1], t[::-1], w[::-1]
            ts.append(np.ascontiguousarray(t))
            ws.append(np.ascontiguousarray(w))
        return torch.from_numpy(np.stack(xs)), torch.from_numpy(np.stack(ts)), torch.from_numpy(np.stack(ws))


    def nodes(self, rows: np.ndarray) -> list[np.ndarray]:
        """``rows`` grouped by tree node (their parent state), in the order of the parents."""
        parents = self.records["parent"].to_numpy()[rows]
        order = np.argsort(parents, kind="stable")
        cuts = np.flatnonzero(np.diff(parents[order])) + 1
        return [rows[g] for g in np.split(order, cuts)]

    def node_batch(self, groups: Sequence[np.ndarray], input_size: int, moves: Sequence[tuple[int, bool]] | None = None
                   ) -> tuple[torch.Tensor, StateLabels]:
        """The per-state network's batch of tree nodes ``groups`` (``nodes``): inputs ``[B, 2, s, s]``,
        one per node, and the labels of every child record in the world frame; with ``moves``, node
        b's images and pushes are moved by the symmetry ``moves[b]`` (``labels.symmetry``)."""
        xs, index, blends, ts, ws = [], [], [], [], []
        col = self._columns
        for b, group in enumerate(groups):
            p = int(col["parent"][group[0]])
            target, objects = self.target[p], self.objects[p]
            turns, flip = moves[b] if moves is not None else (0, False)
            if turns or flip:
                target, objects = symmetry(target, turns, flip), symmetry(objects, turns, flip)
            xs.append(state_input(target, objects, input_size))
            for i in group:
                push = PushGeometry(int(col["r0"][i]), int(col["c0"][i]), int(col["r1"][i]), int(col["c1"][i]))
                g = symmetric_push(push, turns, flip)
                tm, wm = world_label_maps(objects, g, float(col["label"][i]), int(col["visits"][i]))
                index.append(b)
                blends.append(g.degrees)
                ts.append(tm)
                ws.append(wm)
        labels = StateLabels(torch.tensor(index), torch.tensor(blends, dtype=torch.float64),
                             torch.from_numpy(np.stack(ts)), torch.from_numpy(np.stack(ws)))
        return torch.from_numpy(np.stack(xs)), labels


@dataclass(frozen=True)
class StateLabels:
    """The child records of a per-state batch. index: ``[R]`` the node (input) of each record;
    degrees: ``[R]`` its push direction; target, weight: ``[R, 224, 224]`` world-frame label maps."""

    index: torch.Tensor
    degrees: torch.Tensor
    target: torch.Tensor
    weight: torch.Tensor

    def to(self, device: torch.device) -> StateLabels:
        """These labels on ``device``."""
        return StateLabels(*(t.to(device) for t in (self.index, self.degrees, self.target, self.weight)))


def data_folders(data: str | Path | Sequence[str | Path]) -> list[Path]:
    """``data`` as a list of dataset folders (one folder, or a list of them); ``DatasetError`` when
    empty or when a folder is named twice (its records would count double)."""
    folders = [Path(data)] if isinstance(data, str | Path) else [Path(f) for f in data]
    if not folders:
        raise DatasetError("no push dataset folder given")
    resolved = [f.resolve() for f in folders]
    if len(set(resolved)) < len(resolved):
        raise DatasetError(f"{[str(f) for f in folders]}: a dataset folder is named twice")
    return folders


__all__ = ["PushData", "StateLabels", "data_folders"]
