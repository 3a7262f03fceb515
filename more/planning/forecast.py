"""A push's effect on the target, forecast from the heightmap without simulating it.

The PPN baseline simulates nothing, so the one push rule (``more.world.push_rule``) cannot judge
its candidates before they are executed. This forecast catches the fault that ends an episode,
the target sent off the table: a push whose line passes within ``CARRY_PX`` of the target's centre
carries it to about the push's end; when that end is within ``EDGE_MARGIN_PX`` of the table's edge
and nearer to it than the target is now, the push is risky. The numbers are geometric: 35 px (7 cm)
is a large block's half-length plus the fingers' half-width, 25 px (5 cm) a block's half-width.
"""

from __future__ import annotations

import numpy as np

from more.world.observation import Observation
from more.world.pushes import Push

CARRY_PX = 35.0
"""A target whose centre is this close to the push's line (pixels) is carried along."""
EDGE_MARGIN_PX = 25.0
"""A carried target ending this close to the table's edge (pixels) may fall off."""


def edge_distance(rc: np.ndarray, shape: tuple[int, int]) -> float:
    """Pixels from ``(row, col)`` to the nearest edge of an image of ``shape`` (negative: off it)."""
    h, w = shape
    return float(min(rc[0], rc[1], h - 1 - rc[0], w - 1 - rc[1]))


def carried_target(push: Push, obs: Observation) -> np.ndarray | None:
    """The target centre's forecast ``(row, col)`` after ``push``, or None when the push does not
    reach it (no target pixel seen, or its centre is off the push's line or behind its start)."""
    rows, cols = np.nonzero(obs.target_mask)
    if not len(rows):
        return None
    centre = np.array([rows.mean(), cols.mean()])
    start = np.asarray(push.start, float)
    u = np.asarray(push.direction, float)
    along = float((centre - start) @ u)
    across = abs(float((centre - start) @ np.array([-u[1], u[0]])))
    if across > CARRY_PX or along < 0 or along > push.length + CARRY_PX:
        return None
    return centre + max(push.length - along, 0.0) * u


def risks_target(push: Push, obs: Observation) -> bool:
    """Whether ``push`` may send the target off the table (module docstring)."""
    moved = carried_target(push, obs)
    if moved is None:
        return False
    rows, cols = np.nonzero(obs.target_mask)
    now = edge_distance(np.array([rows.mean(), cols.mean()]), obs.shape)
    after = edge_distance(moved, obs.shape)
    return after < EDGE_MARGIN_PX and after < now
