"""The trained PPN as the search's prior (``more.search.Prior``) and as the PPN-only planner's scorer.

``score_pushes`` scores every candidate push of one state, clipped to [0, 1.2]. A per-state network
(``PPNState``) runs once on the state and each candidate reads its value at its start pixel
(``direction_values``); the paper's network gets one input per candidate, rotated into its push
frame, in one batch (docs/REFERENCE.md §10 "Inference"), and a value is the max of the output over
the 7x7 window at the rotated start pixel.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch import nn

from more.learning.backbone import fuse_batchnorm
from more.learning.checkpoint import load_trained, resolve_device
from more.learning.ppn.labels import (
    IMAGE,
    READ_WINDOW,
    VALUE_MAX,
    PushGeometry,
    direction_blend,
    ppn_input,
    read_values,
    state_images,
    state_input,
)
from more.learning.ppn.net import build_ppn
from more.world.observation import Observation
from more.world.pushes import Push


def geometry(push: Push) -> PushGeometry:
    return PushGeometry(push.start[0], push.start[1], push.end[0], push.end[1])


@torch.inference_mode()
def score_pushes(model: nn.Module, target: np.ndarray, objects: np.ndarray, pushes: Sequence[PushGeometry],
                 device: torch.device | None = None, clip: bool = True) -> np.ndarray:
    """``[len(pushes)]`` values of the pushes from one state.

    Args:
        model: a PPN in eval mode (``more.learning.ppn.net``).
        target, objects: ``[224, 224]`` uint8 state images (``state_images``).
        pushes: the candidates.
        device: where the model lives (default: that of its first parameter).
        clip: clip to [0, 1.2] (eta), as every user of the values does.
    """
    if not pushes:
        return np.zeros(0, np.float32)
    device = device or next(model.parameters()).device
    if model.frame == "state":
        x = torch.from_numpy(state_input(target, objects, model.input_size)[None]).to(device)
        values = direction_values(model(x)[0].float().cpu().numpy(), pushes)
    else:
        x = torch.from_numpy(ppn_input(target, objects, pushes, model.input_size)).to(device)
        values = read_values(model(x)[:, 0].float().cpu().numpy(), pushes)
    return np.clip(values, 0.0, VALUE_MAX) if clip else values


def bilinear_weights(pixels: np.ndarray, size: int, full: int = IMAGE) -> np.ndarray:
    """``[len(pixels), size]``: how PyTorch's bilinear upsampling (align_corners=False) of an axis of
    ``size`` to ``full`` makes each of the ``pixels`` of the full axis out of the coarse ones."""
    src = np.maximum((pixels + 0.5) * (size / full) - 0.5, 0.0)
    i0 = np.floor(src).astype(int)
    i1 = np.minimum(i0 + 1, size - 1)
    frac = src - i0
    w = np.zeros((len(pixels), size))
    np.add.at(w, (np.arange(len(pixels)), i0), 1.0 - frac)
    np.add.at(w, (np.arange(len(pixels)), i1), frac)
    return w


def direction_values(coarse: np.ndarray, pushes: Sequence[PushGeometry]) -> np.ndarray:
    """Each push's value from a per-state output ``[K, h, w]``: the max over the 7x7 window at its
    start pixel of the map upsampled bilinearly to 224 x 224 and blended between the two direction
    channels nearest its direction (``direction_blend``); computed on each window only (separable
    bilinear weights), the same values as upsampling the whole map."""
    half = READ_WINDOW // 2
    values = np.empty(len(pushes), np.float32)
    for k, push in enumerate(pushes):
        rows = np.arange(max(push.r0 - half, 0), min(push.r0 + half + 1, IMAGE))
        cols = np.arange(max(push.c0 - half, 0), min(push.c0 + half + 1, IMAGE))
        k0, k1, a = direction_blend(push.degrees, len(coarse))
        blend = (1.0 - a) * coarse[k0] + a * coarse[k1]
        values[k] = (bilinear_weights(rows, coarse.shape[1]) @ blend @ bilinear_weights(cols, coarse.shape[2]).T).max()
    return values


def load_model(model_dir: str | Path, device: str = "auto") -> nn.Module:
    """A trained PPN from a ``train_ppn`` output folder (``more.learning.checkpoint.load_trained``), in eval
    mode on ``device``, batch norms folded into the convs (``fuse_batchnorm``), channels_last on the
    CPU. For inference only: to train further, build the network and load ``model.pt`` instead."""
    model = load_trained(model_dir, build_ppn)
    dev = resolve_device(device)
    model = fuse_batchnorm(model.to(dev).eval())
    if dev.type == "cpu":
        model = model.to(memory_format=torch.channels_last)
    return model


class PPNPrior:
    """``Prior`` over pushes: the PPN's clipped value of each candidate.

    Attributes:
        model: the network (eval mode). device: where it runs.
    """

    def __init__(self, model_dir: str | Path | None = None, device: str = "auto", model: nn.Module | None = None):
        if model is None and model_dir is None:
            raise ValueError("PPNPrior needs model_dir (a train_ppn output folder) or model")
        self.model = model.eval() if model is not None else load_model(model_dir, device)
        self.device = next(self.model.parameters()).device

    def score(self, observation: Observation, actions: Sequence[Push]) -> np.ndarray:
        target, objects = state_images(observation)
        return score_pushes(self.model, target, objects, [geometry(a) for a in actions], self.device)
