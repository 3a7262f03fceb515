"""Training of the push prediction network on MCTS trees (paper §IV-C, docs/REFERENCE.md §10).

For the paper's network one record = one input (the parent state in the push's frame) and its
label and weight maps (``more.learning.ppn.labels.label_maps``). The per-state network trains a
tree node at a time: one input (the parent state in the world frame) and every child record's maps
carried into that frame (``world_label_maps``), each read from the output channel of its push's
direction (``state_loss``). Loss: SmoothL1 (beta 0.8, no reduction) times the weight map, summed
over pixels and divided by the number of records. Two stages as the paper, each a call of ``train``:
stage 1 from scratch (batch 8, lr 1e-4, cosine annealing to 1e-8 over its epochs), stage 2 from stage
1's weights (batch 28, lr 1e-5). Unlike the reference, arrangements are split into training and
held-out validation (every ``val_every``-th arrangement by name, with all its switches and trials),
and each epoch reports

* ``val_loss``: the same weighted loss on held-out records;
* ``val_top1`` / ``val_top3``: over held-out search roots, how often one of the PPN's best 1 / 3
  pushes (among the root's expanded children) is one MCTS rated best (its largest best return), with
  ``random_top1`` / ``random_top3`` the expected rates of a uniformly random ranking.

``checkpoint.pt`` is replaced atomically after every epoch (a killed run resumes); ``model.pt`` and
``model.json`` are read by ``more.learning.ppn.prior.load_model``; ``metrics.csv`` / ``metrics.json`` are the
DVC plots and metrics.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from functools import cached_property
from math import comb
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch import nn
from tqdm import tqdm

from more.learning.checkpoint import (
    CheckpointError,
    load_checkpoint,
    mismatch,
    open_run,
    resolve_device,
    save_trained,
    start_run,
)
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
from more.learning.ppn.net import build_ppn
from more.learning.ppn.prior import score_pushes
from more.learning.ppn.store import REJECTED_CHILD, iter_shards


@dataclass(frozen=True)
class PPNTrainConfig:
    """Attributes: model / model_kwargs: ``more.learning.ppn.net.build_ppn`` arguments; epochs, batch_size, lr,
    lr_min (cosine annealing, T_max = epochs, stepped per epoch); optimizer ``adam`` (default) or
    ``sgd`` (the reference's, with momentum and weight_decay); beta: SmoothL1 beta; init: a
    ``model.pt`` to start from (stage 2: stage 1's); val_every: every k-th arrangement (sorted by name)
    is held out; data_ratio: keep every round(1 / ratio)-th training arrangement (the ablation's
    fractions; held-out ones are never dropped); mirror: flip half of the training records across
    the push axis (not in the reference: the six shapes are mirror-symmetric and the physics is
    isotropic, so a mirrored scene is a valid scene with the same return); seed; threads: torch CPU
    threads (0 = default);
    channels_last: train in that memory format (~1.5x faster here). With torch 2.13's oneDNN some
    narrow channels_last nets crash (SIGSEGV) in the backward pass of odd-sized batches (measured:
    the old rotated-input CPU net at width 12 and input 160; width 16 ran every size tried, 1-9,
    27, 28); set it False if a custom model dies that way;
    device: ``auto`` (CUDA when present), ``cpu`` or ``cuda`` (``resolve_device``); the checkpoints
    are loadable on any device; validate_epochs: the held-out metrics after every k-th epoch and
    always after the last (0: only after the last; the other rows leave them empty). Validation
    does not touch the weights: a run trains the same network whatever k is."""

    model: str = "ppn_state"
    model_kwargs: dict | None = None
    epochs: int = 8
    batch_size: int = 8
    lr: float = 1e-4
    lr_min: float = 1e-8
    optimizer: str = "adam"
    momentum: float = 0.9
    weight_decay: float = 2e-5
    beta: float = 0.8
    init: str | None = None
    val_every: int = 4
    data_ratio: float = 1.0
    mirror: bool = True
    node_batch: int = 4
    seed: int = 0
    threads: int = 0
    channels_last: bool = True
    device: str = "auto"
    validate_epochs: int = 1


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


def state_loss(coarse: torch.Tensor, labels: StateLabels, beta: float) -> torch.Tensor:
    """The weighted SmoothL1 of ``weighted_loss`` for a per-state network: each record's map is its
    node's output ``[K, h, w]`` blended between the two direction channels nearest its push and
    upsampled bilinearly to 224 x 224; summed over pixels, divided by the number of records. Equal
    to the mean of every record's loss computed alone (``tests/test_ppn_state.py``)."""
    k = coarse.shape[1]
    u = torch.remainder(labels.degrees, 360.0) / (360.0 / k)
    k0 = torch.floor(u).long() % k
    a = (u - torch.floor(u)).to(coarse.dtype)[:, None, None]
    rows = coarse[labels.index]
    blend = (1 - a) * rows[torch.arange(len(k0)), k0] + a * rows[torch.arange(len(k0)), (k0 + 1) % k]
    pred = nn.functional.interpolate(blend[:, None], size=labels.target.shape[-2:], mode="bilinear",
                                     align_corners=False)[:, 0]
    loss = nn.functional.smooth_l1_loss(pred, labels.target, reduction="none", beta=beta) * labels.weight
    return loss.sum() / len(k0)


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


def weighted_loss(out: torch.Tensor, target: torch.Tensor, weight: torch.Tensor, beta: float) -> torch.Tensor:
    """SmoothL1(out, target) * weight, summed over pixels, / batch size (docs/REFERENCE.md §10 "Loss")."""
    return (nn.functional.smooth_l1_loss(out[:, 0], target, reduction="none", beta=beta) * weight).sum() / len(out)


VALIDATION_KEYS = ("val_loss", "val_roots", "val_top1", "random_top1", "val_top3", "random_top3")
"""The held-out columns of a PPN training's metrics (``validation_loss`` and ``agreement``)."""


def random_hit_rate(n: int, best: int, k: int) -> float:
    """Probability that a uniformly random ranking of ``n`` items puts one of ``best`` in its top ``k``."""
    k = min(k, n)
    return 1.0 - comb(n - best, k) / comb(n, k)


@torch.no_grad()
def agreement(model: nn.Module, data: PushData, rows: np.ndarray, ks: tuple[int, ...] = (1, 3)) -> dict:
    """Top-k agreement of the PPN with MCTS on the search roots among ``rows`` (roots with >= 2
    children), and the random baseline; see the module docstring."""
    model.eval()
    sub = data.records.iloc[rows]
    sub = sub[sub["depth"] == 0]
    hits = {k: [] for k in ks}
    chance = {k: [] for k in ks}
    for _, group in sub.groupby("root", sort=True):
        if len(group) < 2:
            continue
        p = int(group["parent"].iloc[0])
        pushes = [PushGeometry(int(r.r0), int(r.c0), int(r.r1), int(r.c1)) for r in group.itertuples()]
        values = score_pushes(model, data.target[p], data.objects[p], pushes)
        labels = group["label"].to_numpy()
        best = labels >= labels.max() - 1e-6
        order = np.argsort(-values, kind="stable")
        for k in ks:
            hits[k].append(bool(best[order[:k]].any()))
            chance[k].append(random_hit_rate(len(labels), int(best.sum()), k))
    out = {"val_roots": len(hits[ks[0]])}
    for k in ks:
        out[f"val_top{k}"] = float(np.mean(hits[k])) if hits[k] else float("nan")
        out[f"random_top{k}"] = float(np.mean(chance[k])) if chance[k] else float("nan")
    return out


@torch.no_grad()
def validation_loss(model: nn.Module, data: PushData, rows: np.ndarray, beta: float, batch_size: int = 32) -> float:
    model.eval()
    device = next(model.parameters()).device
    total = 0.0
    if model.frame == "state":
        groups = data.nodes(rows)
        for b in range(0, len(groups), 4):
            x, labels = data.node_batch(groups[b:b + 4], model.input_size)
            total += float(state_loss(model(x.to(device)), labels.to(device), beta)) * len(labels.index)
        return total / max(len(rows), 1)
    for b in range(0, len(rows), batch_size):
        x, t, w = (v.to(device) for v in data.batch(rows[b:b + batch_size], model.input_size))
        total += float(weighted_loss(model(x), t, w, beta)) * len(x)
    return total / max(len(rows), 1)


def _epoch(model: nn.Module, data: PushData, rows: np.ndarray, cfg: PPNTrainConfig,
           rng: np.random.Generator) -> Iterator[torch.Tensor]:
    """One epoch's batch losses in a random order: tree nodes for a per-state network (each under a
    random symmetry with ``mirror``), records for a push-frame one (half flipped with ``mirror``)."""
    device = next(model.parameters()).device
    if model.frame == "state":
        groups = data.nodes(rows)
        groups = [groups[i] for i in rng.permutation(len(groups))]
        for b in range(0, len(groups), cfg.node_batch):
            chunk = groups[b:b + cfg.node_batch]
            moves = [(int(rng.integers(4)), bool(rng.integers(2))) for _ in chunk] if cfg.mirror else None
            x, labels = data.node_batch(chunk, model.input_size, moves)
            yield state_loss(model(x.to(device)), labels.to(device), cfg.beta)
        return
    order = rows[rng.permutation(len(rows))]
    for b in range(0, len(order), cfg.batch_size):
        batch = order[b:b + cfg.batch_size]
        mirror = rng.random(len(batch)) < 0.5 if cfg.mirror else None
        x, t, w = (v.to(device) for v in data.batch(batch, model.input_size, mirror))
        yield weighted_loss(model(x), t, w, cfg.beta)


def train(data: str | Path | Sequence[str | Path] | PushData, out: str | Path, config: PPNTrainConfig | None = None,
          progress: bool = True, max_epochs: int | None = None) -> dict:
    """Train one stage (or resume it) into ``out`` on ``data`` (a dataset folder, a list of folders
    trained on as one union, or loaded data); returns the last epoch's metrics. ``max_epochs``
    caps the epochs run by this call (a time-sliced job: the next call resumes from the checkpoint;
    ``model.pt`` is written only once the stage is complete)."""
    cfg = config or PPNTrainConfig()
    out = start_run(out, cfg.threads, cfg.seed)
    dataset = data if isinstance(data, PushData) else PushData.load(data)
    train_rows, val_rows = dataset.split(cfg.val_every, cfg.data_ratio)
    if not len(train_rows) or not len(val_rows):
        raise DatasetError(f"{data}: {dataset.records['arrangement'].nunique()} arrangements give no training "
                           f"or no held-out records (val_every={cfg.val_every}, data_ratio={cfg.data_ratio})")
    kwargs = dict(cfg.model_kwargs or {})
    model = build_ppn(cfg.model, **kwargs)
    if cfg.init:
        try:
            model.load_state_dict(load_checkpoint(cfg.init))
        except RuntimeError as e:  # another architecture
            raise CheckpointError(f"{cfg.init}: does not fit {cfg.model} {kwargs} ({mismatch(e)})") from None
    model = model.to(resolve_device(cfg.device))
    if cfg.channels_last:
        model = model.to(memory_format=torch.channels_last)
    run = open_run(model, cfg, out)
    opt, sched, start, history = run.opt, run.sched, run.start, run.history
    sizes = {"train_records": len(train_rows), "val_records": len(val_rows)}
    stop = cfg.epochs if max_epochs is None else min(cfg.epochs, start + max_epochs)
    for epoch in tqdm(range(start, stop), desc="train ppn", unit="epoch", disable=not progress,
                      initial=start, total=cfg.epochs, dynamic_ncols=True):
        t0 = time.perf_counter()
        rng = np.random.default_rng([cfg.seed, epoch])
        model.train()
        losses = []
        for loss in _epoch(model, dataset, train_rows, cfg, rng):
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
        sched.step()
        last = epoch + 1 == cfg.epochs
        if last or (cfg.validate_epochs and (epoch + 1) % cfg.validate_epochs == 0):
            held_out = {"val_loss": validation_loss(model, dataset, val_rows, cfg.beta),
                        **agreement(model, dataset, val_rows)}
        else:
            held_out = dict.fromkeys(VALIDATION_KEYS, float("nan"))
        row = {"epoch": epoch + 1, "train_loss": float(np.mean(losses)), **held_out,
               "lr": float(opt.param_groups[0]["lr"]), **sizes, "seconds": time.perf_counter() - t0}
        history.append(row)
        run.save()
    if stop < cfg.epochs:
        return history[-1]
    save_trained(out, model, cfg.model, kwargs)
    return history[-1] if history else {}


__all__ = ["PPNTrainConfig", "PushData", "agreement", "data_folders", "random_hit_rate", "train", "weighted_loss"]
