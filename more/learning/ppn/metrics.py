"""The PPN's held-out metrics, after an epoch of ``more.learning.ppn.train``:

* ``val_loss``: the training loss on held-out records;
* ``val_top1`` / ``val_top3``: over held-out search roots, how often one of the PPN's best 1 / 3
  pushes (among the root's expanded children) is one MCTS rated best (its largest best return), with
  ``random_top1`` / ``random_top3`` the expected rates of a uniformly random ranking.
"""

from __future__ import annotations

from math import comb

import numpy as np
import torch
from torch import nn

from more.learning.ppn.data import PushData
from more.learning.ppn.labels import PushGeometry
from more.learning.ppn.losses import state_loss, weighted_loss
from more.learning.ppn.prior import score_pushes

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


__all__ = ["VALIDATION_KEYS", "agreement", "random_hit_rate", "validation_loss"]
