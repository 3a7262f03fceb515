"""Training of the grasp network on the shards of ``more.learning.gpn.data`` (docs/REFERENCE.md §7).

SmoothL1 between the network's score and the label at every labelled (orientation, row, col), each
pixel weighted (successes x2), averaged over the weights. Scenes are split into training and held-out
validation by scene index. Each epoch appends a row to ``metrics.csv`` (DVC plots) and rewrites
``metrics.json`` (DVC metrics): losses, the AUC of the score on held-out executed grasps, and the
precision of held-out grasps scored above 0.8. ``checkpoint.pt`` (model, optimiser, scheduler, epoch)
is replaced atomically after every epoch, so a killed run resumes; ``model.pt`` holds the final
weights and ``model.json`` the architecture, both read by ``more.learning.gpn.evaluator.GPNGrasp``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from torch import nn
from tqdm import tqdm

from more.learning.checkpoint import open_run, resolve_device, save_trained, start_run
from more.learning.gpn.data import KIND_EXECUTED, iter_shards
from more.learning.gpn.net import build_gpn, gpn_input
from more.world.analytic_grasp import AnalyticGrasp
from more.world.grasp import N_ORIENTATIONS
from more.world.observation import Observation


@dataclass(frozen=True)
class TrainConfig:
    """The grasp network's training. The reference trains with SGD (lr 5e-5, momentum 0.9, weight
    decay 2e-5) over 20,000 online iterations, far too slow from scratch on a CPU in minutes, so Adam
    is the default. Training runs in channels_last (27 % faster here); with torch 2.13's oneDNN a
    GPNFast narrower than width 12 crashes in that layout's backward pass, so keep width >= 12."""

    model: str = "gpn_fast"
    """``more.learning.gpn.net.build_gpn``'s name of the network."""
    model_kwargs: dict | None = None
    """``build_gpn``'s other arguments (width, ...)."""
    epochs: int = 30
    batch_size: int = 8
    optimizer: str = "adam"
    """``adam`` or ``sgd`` (the reference's, with ``momentum`` and ``weight_decay``)."""
    lr: float = 1e-3
    lr_min: float = 1e-5
    """Cosine annealing of the lr from ``lr`` to this over the epochs."""
    weight_decay: float = 2e-5
    momentum: float = 0.9
    val_every: int = 7
    """Every k-th scene is held out."""
    augment: bool = True
    """Random 90-degree rotations and flips, the orientation index remapped."""
    beta: float = 1.0
    """SmoothL1 beta."""
    seed: int = 0
    threads: int = 0
    """Torch CPU threads (0: torch's default)."""
    device: str = "auto"
    """``auto`` (CUDA when present), ``cpu`` or ``cuda``; the checkpoints load on any device."""
    unchecked_weight: float = 0.0
    """Weight factor of the labels whose grasp the evaluator's post-checks would zero
    (``AnalyticGrasp.post_checks``, as ``GPNGrasp`` applies them), in training and in the held-out
    metrics; 0 drops them, 1 keeps every label as it was collected. Below 1 the network is asked
    mostly what it is asked in use: whether a grasp with free finger footprints succeeds. Trained on
    every label alike, it also learns that grasps near other blocks fail, and that blurs into the
    narrow free gaps a push opens."""
    validate_epochs: int = 1
    """The held-out metrics after every k-th epoch and always after the last (0: only after the
    last; the other rows leave them empty). Validation does not touch the weights: a run trains the
    same network whatever k is."""


VALIDATION_KEYS = ("val_loss", "val_auc", "val_precision_08", "val_above_08", "val_executed")
"""The held-out columns of a GPN training's metrics (``evaluate_scenes``)."""


@dataclass
class _Scene:
    x: torch.Tensor  # [4, H, W]
    idx: np.ndarray  # [n, 3] orientation, row, col
    label: np.ndarray
    weight: np.ndarray
    executed: np.ndarray  # bool [n]


def load_scenes(folder: str | Path, unchecked_weight: float = 0.0) -> tuple[list[_Scene], list[int]]:
    """Every shard of ``folder`` as network input and labels (``unchecked_weight``: see ``TrainConfig``)."""
    scenes, ids = [], []
    for _, d in iter_shards(folder):
        obs = Observation(d["color"], d["height"].astype(np.float32), d["seg"].astype(np.int32))
        idx = np.stack([d["orientation"].astype(int), d["row"].astype(int), d["col"].astype(int)], axis=1)
        weight = d["weight"].astype(np.float32)
        if unchecked_weight != 1.0:
            weight = np.where(passes_post_checks(obs, idx), weight, weight * np.float32(unchecked_weight))
        keep = weight > 0
        scenes.append(_Scene(gpn_input(obs), idx[keep], d["label"][keep].astype(np.float32), weight[keep],
                             (d["kind"] == KIND_EXECUTED)[keep]))
        ids.append(int(d["scene"]))
    return scenes, ids


def passes_post_checks(obs: Observation, idx: np.ndarray) -> np.ndarray:
    """``bool[n]``: whether each labelled grasp ``idx[k] = (orientation, row, col)`` keeps a nonzero
    factor under the stable post-checks, with the object under its centre as the target."""
    checks = AnalyticGrasp()
    keep = np.zeros(len(idx), bool)
    labels = obs.seg[idx[:, 1], idx[:, 2]]
    for label in np.unique(labels[labels > 0]):
        rows, cols, factor = checks.post_checks(Observation(obs.color, obs.height, obs.seg, target_label=int(label)))
        pixel = {(int(r), int(c)): k for k, (r, c) in enumerate(zip(rows, cols, strict=True))}
        for k in np.flatnonzero(labels == label):
            j = pixel.get((int(idx[k, 1]), int(idx[k, 2])))
            keep[k] = j is not None and factor[idx[k, 0], j] > 0
    return keep


def augment(x: torch.Tensor, idx: np.ndarray, k: int, flip: bool) -> tuple[torch.Tensor, np.ndarray]:
    """Rotate the input by k quarter turns counter-clockwise on screen (``torch.rot90`` on
    (row, col)), then optionally flip the columns; remap (orientation, row, col) to match.
    A quarter turn maps pixel (r, c) to (W-1-c, r) and a closing-axis angle theta to theta - pi/2
    (orientation i -> i - 4); a column flip maps (r, c) to (r, W-1-c) and theta to pi - theta
    (i -> 8 - i). Grasping is invariant under both, so labels carry over."""
    h, w = x.shape[-2:]
    i, r, c = idx[:, 0].copy(), idx[:, 1].copy(), idx[:, 2].copy()
    for _ in range(k % 4):
        r, c = w - 1 - c, r
        i = i - N_ORIENTATIONS // 4
    x = torch.rot90(x, k % 4, dims=(-2, -1))
    if flip:
        x = torch.flip(x, dims=(-1,))
        c = w - 1 - c
        i = N_ORIENTATIONS // 2 - i
    return x, np.stack([i % N_ORIENTATIONS, r, c], axis=1)


def auc(scores: np.ndarray, labels: np.ndarray) -> float:
    """Area under the ROC curve (rank statistic); NaN without both classes."""
    pos, neg = scores[labels > 0.5], scores[labels <= 0.5]
    if len(pos) == 0 or len(neg) == 0:
        return float("nan")
    ranks = np.argsort(np.argsort(np.concatenate([pos, neg]), kind="stable"), kind="stable") + 1.0
    return float((ranks[: len(pos)].sum() - len(pos) * (len(pos) + 1) / 2) / (len(pos) * len(neg)))


def _loss(model: nn.Module, batch: list[tuple[torch.Tensor, np.ndarray, np.ndarray, np.ndarray]],
          beta: float) -> tuple[torch.Tensor, list[torch.Tensor]]:
    device = next(model.parameters()).device
    x = torch.stack([b[0] for b in batch]).to(device).contiguous(memory_format=torch.channels_last)
    out = model(x)
    preds, total, wsum = [], 0.0, 0.0
    for k, (_, idx, label, weight) in enumerate(batch):
        p = out[k, idx[:, 0], idx[:, 1], idx[:, 2]]
        w = torch.from_numpy(weight).to(device)
        total = total + (nn.functional.smooth_l1_loss(p, torch.from_numpy(label).to(device), reduction="none",
                                                      beta=beta) * w).sum()
        wsum += float(weight.sum())
        preds.append(p.detach().cpu())
    return total / max(wsum, 1e-9), preds


def train(data: str | Path, out: str | Path, config: TrainConfig | None = None, progress: bool = True) -> dict:
    """Train (or resume) and return the final metrics."""
    cfg = config or TrainConfig()
    out = start_run(out, cfg.threads, cfg.seed)
    scenes, ids = load_scenes(data, cfg.unchecked_weight)
    train_set = [s for s, i in zip(scenes, ids, strict=True) if i % cfg.val_every != 0]
    val_set = [s for s, i in zip(scenes, ids, strict=True) if i % cfg.val_every == 0]
    if not train_set or not val_set:
        raise ValueError(f"{data}: {len(scenes)} scenes give no training or no validation scene")
    kwargs = dict(cfg.model_kwargs or {})
    model = build_gpn(cfg.model, **kwargs).to(resolve_device(cfg.device)).to(memory_format=torch.channels_last)
    run = open_run(model, cfg, out)
    opt, sched, start, history = run.opt, run.sched, run.start, run.history
    rng = np.random.default_rng([cfg.seed, start])
    for epoch in tqdm(range(start, cfg.epochs), desc="train gpn", unit="epoch", disable=not progress,
                      initial=start, total=cfg.epochs, dynamic_ncols=True):
        t0 = time.perf_counter()
        model.train()
        order = rng.permutation(len(train_set))
        losses = []
        for b in range(0, len(order), cfg.batch_size):
            batch = []
            for j in order[b: b + cfg.batch_size]:
                s = train_set[j]
                x, idx = (augment(s.x, s.idx, int(rng.integers(4)), bool(rng.integers(2))) if cfg.augment
                          else (s.x, s.idx))
                batch.append((x, idx, s.label, s.weight))
            loss, _ = _loss(model, batch, cfg.beta)
            opt.zero_grad()
            loss.backward()
            opt.step()
            losses.append(loss.item())
        sched.step()
        if epoch + 1 == cfg.epochs or (cfg.validate_epochs and (epoch + 1) % cfg.validate_epochs == 0):
            held_out = evaluate_scenes(model, val_set, cfg.beta)
        else:
            held_out = dict.fromkeys(VALIDATION_KEYS, float("nan"))
        row = {"epoch": epoch + 1, "train_loss": float(np.mean(losses)), **held_out,
               "lr": float(opt.param_groups[0]["lr"]), "seconds": time.perf_counter() - t0}
        history.append(row)
        run.save()
    save_trained(out, model, cfg.model, kwargs)
    return history[-1] if history else {}


@torch.no_grad()
def evaluate_scenes(model: nn.Module, scenes: list[_Scene], beta: float) -> dict:
    """Held-out loss, and over executed grasps: AUC and precision/count of scores above 0.8."""
    model.eval()
    losses, scores, labels = [], [], []
    for s in scenes:
        loss, preds = _loss(model, [(s.x, s.idx, s.label, s.weight)], beta)
        losses.append(float(loss))
        scores.append(preds[0].numpy()[s.executed])
        labels.append(s.label[s.executed])
    sc, lb = np.concatenate(scores), np.concatenate(labels)
    above = sc > 0.8
    return {"val_loss": float(np.mean(losses)), "val_auc": auc(sc, lb),
            "val_precision_08": float(lb[above].mean()) if above.any() else float("nan"),
            "val_above_08": int(above.sum()), "val_executed": int(len(lb))}
