"""What every grasp evaluator returns, and how a grasp estimate becomes a world action."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace

N_ORIENTATIONS = 16
"""Grasp orientations i * pi/8, i = 0..15 (docs/REFERENCE.md §7); i and i + 8 are the same jaw pose."""


@dataclass(frozen=True)
class GraspEstimate:
    """Best grasp of a state.

    Attributes:
        score: grasp quality on the GPN's scale: > 0.8 execute, > 1.0 terminal in planning (docs/DESIGN.md §6).
        row, col: grasp centre, heightmap pixels.
        angle_index: i in 0..15; the closing axis has image-plane angle ``i * pi / 8`` =
            atan2(d_row, d_col), i.e. world direction (sin, cos) of that angle (0 closes along world y).
    """

    score: float
    row: int
    col: int
    angle_index: int

    @property
    def angle(self) -> float:
        """Image-plane angle of the closing axis, radians."""
        return self.angle_index * math.pi / (N_ORIENTATIONS // 2)

    def world_xy(self, workspace: Workspace = WORKSPACE) -> np.ndarray:
        """Grasp centre (x, y), metres, world: the centre of pixel (row, col)."""
        return workspace.pix_to_world((self.row + 0.5, self.col + 0.5))

    def surface_z(self, obs: Observation) -> float:
        """Height of the surface under the grasp centre, metres above the table."""
        return float(obs.height[self.row, self.col])


class GraspEvaluator(Protocol):
    """Anything that scores the grasps of a state: the analytic evaluator, the GPN."""

    def evaluate(self, obs: Observation) -> GraspEstimate: ...
