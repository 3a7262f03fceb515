"""The PPN's training losses (docs/REFERENCE.md §10 "Loss"): SmoothL1 (beta 0.8, no reduction)
times the weight map, summed over pixels and divided by the number of records."""

from __future__ import annotations

import torch
from torch import nn

from more.learning.ppn.data import StateLabels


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


def weighted_loss(out: torch.Tensor, target: torch.Tensor, weight: torch.Tensor, beta: float) -> torch.Tensor:
    """SmoothL1(out, target) * weight, summed over pixels, / batch size (docs/REFERENCE.md §10 "Loss")."""
    return (nn.functional.smooth_l1_loss(out[:, 0], target, reduction="none", beta=beta) * weight).sum() / len(out)


__all__ = ["state_loss", "weighted_loss"]
