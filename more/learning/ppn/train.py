"""Training of the push prediction network on MCTS trees (paper §IV-C, docs/REFERENCE.md §10): the
loop. Its data and batches are ``more.learning.ppn.data``, its losses ``losses`` (the per-state
network reads each child record from the output channel of its push's direction, ``state_loss``),
its held-out metrics ``metrics``. Two stages as the paper, each a call of ``train``:
stage 1 from scratch (batch 8, lr 1e-4, cosine annealing to 1e-8 over its epochs), stage 2 from stage
1's weights (batch 28, lr 1e-5). Unlike the reference, arrangements are split into training and
held-out validation (every ``val_every``-th arrangement by name, with all its switches and trials),
and each epoch reports the held-out metrics (``more.learning.ppn.metrics``).

``checkpoint.pt`` is replaced atomically after every epoch (a killed run resumes); ``model.pt`` and
``model.json`` are read by ``more.learning.ppn.prior.load_model``; ``metrics.csv`` / ``metrics.json`` are the
DVC plots and metrics.
"""

from __future__ import annotations

import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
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
from more.learning.ppn.data import PushData
from more.learning.ppn.losses import state_loss, weighted_loss
from more.learning.ppn.metrics import VALIDATION_KEYS, agreement, validation_loss
from more.learning.ppn.net import build_ppn


@dataclass(frozen=True)
class PPNTrainConfig:
    """One stage of the push network's training (cosine annealing, T_max = epochs, stepped per epoch)."""

    model: str = "ppn_state"
    """``more.learning.ppn.net.build_ppn``'s name of the network."""
    model_kwargs: dict | None = None
    """``build_ppn``'s other arguments (width, input_size, ...)."""
    epochs: int = 8
    batch_size: int = 8
    """Records per batch of a push-frame network (a per-state one batches ``node_batch`` nodes)."""
    lr: float = 1e-4
    lr_min: float = 1e-8
    optimizer: str = "adam"
    """``adam`` or ``sgd`` (the reference's, with ``momentum`` and ``weight_decay``)."""
    momentum: float = 0.9
    weight_decay: float = 2e-5
    beta: float = 0.8
    """SmoothL1 beta."""
    init: str | None = None
    """A ``model.pt`` to start from (stage 2: stage 1's)."""
    val_every: int = 4
    """Every k-th arrangement (sorted by name) is held out."""
    data_ratio: float = 1.0
    """Keep every round(1 / ratio)-th training arrangement (the ablation's fractions; held-out ones
    are never dropped)."""
    mirror: bool = True
    """Flip half of the training records across the push axis (a per-state network: a random one of
    the eight symmetries per node). Not in the reference: the six shapes are mirror-symmetric and
    the physics is isotropic, so a mirrored scene is a valid scene with the same return."""
    node_batch: int = 4
    """Tree nodes per batch of a per-state network."""
    seed: int = 0
    threads: int = 0
    """Torch CPU threads (0: torch's default)."""
    channels_last: bool = True
    """Train in that memory format (~1.5x faster here). With torch 2.13's oneDNN some narrow
    channels_last nets crash (SIGSEGV) in the backward pass of odd-sized batches (measured: the old
    rotated-input CPU net at width 12 and input 160; width 16 ran every size tried, 1-9, 27, 28);
    set it False if a custom model dies that way."""
    device: str = "auto"
    """``auto`` (CUDA when present), ``cpu`` or ``cuda`` (``resolve_device``); the checkpoints are
    loadable on any device."""
    validate_epochs: int = 1
    """The held-out metrics after every k-th epoch and always after the last (0: only after the
    last; the other rows leave them empty). Validation does not touch the weights: a run trains the
    same network whatever k is."""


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


__all__ = ["PPNTrainConfig", "train"]
