"""The trained PPN as the search's prior (``more.search.Prior``) and as the PPN-only planner's scorer.

``score_pushes`` scores every candidate push of one state in one batch: each candidate gets its own
input rotated into its push frame (reference-facts §10 "Inference"), and its value is the max of the
output over the 7x7 window at its rotated start pixel, clipped to [0, 1.2].
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch
from torch import nn

from more.actions import Push
from more.checkpoint import load_trained, resolve_device
from more.nets.ppn import build_ppn
from more.push.labels import VALUE_MAX, PushGeometry, ppn_input, read_values, state_images
from more.sim.observation import Observation


def geometry(push: Push) -> PushGeometry:
    return PushGeometry(push.start[0], push.start[1], push.end[0], push.end[1])


@torch.inference_mode()
def score_pushes(model: nn.Module, target: np.ndarray, objects: np.ndarray, pushes: Sequence[PushGeometry],
                 device: torch.device | None = None, clip: bool = True) -> np.ndarray:
    """``[len(pushes)]`` values of the pushes from one state (one forward of ``len(pushes)`` inputs).

    Args:
        model: a PPN in eval mode (``more.nets.ppn``).
        target, objects: ``[224, 224]`` uint8 state images (``state_images``).
        pushes: the candidates.
        device: where the model lives (default: that of its first parameter).
        clip: clip to [0, 1.2] (eta), as every user of the values does.
    """
    if not pushes:
        return np.zeros(0, np.float32)
    device = device or next(model.parameters()).device
    x = torch.from_numpy(ppn_input(target, objects, pushes, model.input_size)).to(device)
    out = model(x)[:, 0].float().cpu().numpy()
    values = read_values(out, pushes)
    return np.clip(values, 0.0, VALUE_MAX) if clip else values


def load_model(model_dir: str | Path, device: str = "auto") -> nn.Module:
    """A trained PPN from a ``train_ppn`` output folder (``more.checkpoint.load_trained``), in eval
    mode on ``device`` (channels_last on the CPU)."""
    model = load_trained(model_dir, build_ppn)
    dev = resolve_device(device)
    model = model.to(dev).eval()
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
