"""The grasp network as a grasp evaluator (``GraspEvaluator``): scores of all 16 orientations of one
state in one forward, restricted to the target and, optionally, the analytic post-checks of
docs/REFERENCE.md §7 (one object between the fingers, free finger footprints)."""

from __future__ import annotations

import numpy as np
import torch

from more.learning.checkpoint import load_trained, resolve_device
from more.learning.gpn.net import build_gpn, gpn_input
from more.world.analytic_grasp import AnalyticGrasp, AnalyticGraspConfig
from more.world.grasp import GraspEstimate
from more.world.observation import Observation

POST_CHECKS = ("none", "reference", "stable")


class GPNGrasp:
    """Grasp evaluator from a trained GPN (``model.pt`` + ``model.json`` written by training).

    Args:
        model_dir: the training output folder.
        post_checks: ``none`` (target pixels only), ``reference`` (times the analytic post-check
            factors of docs/REFERENCE.md §7: free finger footprints, one object between the fingers),
            ``stable`` (``reference`` plus the friction-cone face test); True means ``stable``.
        device: ``auto``, ``cpu``, ``cuda``.
    """

    def __init__(self, model_dir: str, post_checks: str | bool = "stable", device: str = "auto",
                 analytic: AnalyticGraspConfig | None = None) -> None:
        self.device = resolve_device(device)
        self.model = load_trained(model_dir, build_gpn)
        self._ready(post_checks, analytic)

    @classmethod
    def from_module(cls, model: torch.nn.Module, post_checks: str | bool = "stable", device: str = "auto",
                    analytic: AnalyticGraspConfig | None = None) -> GPNGrasp:
        """An evaluator around a model in memory (benchmarks, a model being trained)."""
        self = cls.__new__(cls)
        self.device, self.model = resolve_device(device), model
        self._ready(post_checks, analytic)
        return self

    def _ready(self, post_checks: str | bool, analytic: AnalyticGraspConfig | None) -> None:
        mode = ("stable" if post_checks else "none") if isinstance(post_checks, bool) else str(post_checks)
        if mode not in POST_CHECKS:
            raise ValueError(f"post_checks must be one of {POST_CHECKS}, got {post_checks!r}")
        self.model.to(self.device).eval()
        if self.device.type == "cpu":
            self.model.to(memory_format=torch.channels_last)  # ~1.4x on this CPU (measured)
        self.post_checks = mode
        self.checks = AnalyticGrasp(analytic)

    @torch.no_grad()
    def scores(self, obs: Observation) -> np.ndarray:
        """``[16, H, W]`` raw network scores (orientation i = closing axis at image angle i pi/8)."""
        x = gpn_input(obs)[None].to(self.device)
        return self.model(x)[0].float().cpu().numpy()

    def evaluate(self, obs: Observation) -> GraspEstimate:
        if self.post_checks != "none":
            rows, cols, factor = self.checks.post_checks(obs, stability=self.post_checks == "stable")
            if rows.size and not factor.any():
                # Every grasp is zeroed whatever the network says (a boxed-in target, most planning
                # states): the estimate the product below would give, without the forward.
                return GraspEstimate(0.0, int(rows[0]), int(cols[0]), 0)
            values = self.scores(obs)[:, rows, cols] * factor if rows.size else None
        else:
            rows, cols = np.nonzero(obs.target_mask)  # target only, always (§7 step 1)
            values = self.scores(obs)[:, rows, cols] if rows.size else None
        if values is None:
            return GraspEstimate(0.0, 0, 0, 0)
        i, k = np.unravel_index(int(np.argmax(values)), values.shape)
        return GraspEstimate(float(values[i, k]), int(rows[k]), int(cols[k]), int(i))
