"""The trained PPN as the search's prior (``more.search.Prior``) and as the PPN-only planner's scorer.

``score_pushes`` scores every candidate push of one state in one batch: each candidate gets its own
input rotated into its push frame (docs/REFERENCE.md §10 "Inference"), and its value is the max of the
output over the 7x7 window at its rotated start pixel, clipped to [0, 1.2].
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
    READ_WINDOW,
    VALUE_MAX,
    PushGeometry,
    ppn_input,
    read_values,
    start_in_push_frame,
    state_images,
)
from more.learning.ppn.net import OUTPUT_SIZE, build_ppn
from more.world.observation import Observation
from more.world.pushes import Push


def geometry(push: Push) -> PushGeometry:
    return PushGeometry(push.start[0], push.start[1], push.end[0], push.end[1])


@torch.inference_mode()
def score_pushes(model: nn.Module, target: np.ndarray, objects: np.ndarray, pushes: Sequence[PushGeometry],
                 device: torch.device | None = None, clip: bool = True) -> np.ndarray:
    """``[len(pushes)]`` values of the pushes from one state (one forward of ``len(pushes)`` inputs).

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
    x = torch.from_numpy(ppn_input(target, objects, pushes, model.input_size)).to(device)
    coarse = getattr(model, "forward_coarse", None)
    if coarse is not None:
        values = window_values(coarse(x)[:, 0].float().cpu().numpy(), pushes)
    else:
        values = read_values(model(x)[:, 0].float().cpu().numpy(), pushes)
    return np.clip(values, 0.0, VALUE_MAX) if clip else values


def _bilinear_weights(pixels: np.ndarray, size: int) -> np.ndarray:
    """``[len(pixels), size]``: the weights of a coarse axis of ``size`` in the output pixels of
    PyTorch's bilinear upsampling to ``OUTPUT_SIZE`` (align_corners=False)."""
    src = np.maximum((pixels + 0.5) * (size / OUTPUT_SIZE) - 0.5, 0.0)
    i0 = np.floor(src).astype(int)
    i1 = np.minimum(i0 + 1, size - 1)
    frac = src - i0
    w = np.zeros((len(pixels), size))
    np.add.at(w, (np.arange(len(pixels)), i0), 1.0 - frac)
    np.add.at(w, (np.arange(len(pixels)), i1), frac)
    return w


def window_values(coarse: np.ndarray, pushes: Sequence[PushGeometry]) -> np.ndarray:
    """``read_values`` of the coarse maps ``[n, h, w]`` upsampled to 320, computed on each 7x7 window
    only (separable bilinear weights): the same values without the n x 320 x 320 upsampling."""
    half = READ_WINDOW // 2
    values = np.empty(len(pushes), np.float32)
    for k, push in enumerate(pushes):
        r, c = (int(round(v)) for v in start_in_push_frame(push))
        rows = np.arange(max(r - half, 0), min(r + half + 1, OUTPUT_SIZE))
        cols = np.arange(max(c - half, 0), min(c + half + 1, OUTPUT_SIZE))
        window = _bilinear_weights(rows, coarse.shape[1]) @ coarse[k] @ _bilinear_weights(cols, coarse.shape[2]).T
        values[k] = window.max()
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
