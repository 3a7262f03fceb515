"""Colours and shapes the recordings draw with, in rerun's 2-D space: x = right = column, y = down = row
(``more.world.workspace``: row = world x, col = world y)."""

from __future__ import annotations

import colorsys
import math
from collections.abc import Sequence

import numpy as np

GRASP_OPENING_PX = 48.0
"""Pad-centre gap of the open gripper, pixels (0.096 m at 2 mm/px, ``more.world.gripper.PAD_GAP_OPEN``)."""
PAD_WIDTH_PX = 11.0
"""Pad extent across the jaw (perpendicular to the closing axis), pixels (0.022 m)."""
PAD_DEPTH_PX = 7.5
"""Pad extent along the closing axis, pixels (0.015 m)."""

TARGET_COLOR = (255, 40, 40)
PUSH_COLOR = (0, 200, 255)
GRASP_COLORS = {True: (40, 220, 60), False: (255, 60, 60), None: (255, 210, 0)}
CHOSEN_COLOR = (255, 150, 0)
NODE_COLOR = (90, 140, 200)
ROOT_COLOR = (240, 240, 240)


def label_color(label: int) -> tuple[int, int, int]:
    """A stable, distinct RGB for a non-target object label (golden-ratio hues, reds avoided)."""
    hue = 0.12 + (0.618034 * label) % 0.76  # stay clear of red, which marks the target
    r, g, b = colorsys.hsv_to_rgb(hue, 0.65, 0.95)
    return (round(255 * r), round(255 * g), round(255 * b))


def rc_to_xy(rc: Sequence[float] | np.ndarray) -> np.ndarray:
    """Pixel ``(row, col)`` ``[..., 2]`` -> rerun 2D ``(x, y) = (col, row)``, float32."""
    rc = np.asarray(rc, dtype=np.float32)
    return rc[..., ::-1].copy()


def grasp_strips(
    center_rc: Sequence[float],
    angle_rad: float,
    opening_px: float = GRASP_OPENING_PX,
    pad_width_px: float = PAD_WIDTH_PX,
    pad_depth_px: float = PAD_DEPTH_PX,
) -> list[np.ndarray]:
    """Rerun-space polylines of a grasp: two closed pad rectangles and the jaw line between them.

    ``angle_rad`` is the image-plane angle ``atan2(d_row, d_col)`` of the closing axis
    (``more.world.workspace.image_angle``); pads sit at ``center ± opening/2`` along it.
    """
    cx, cy = float(center_rc[1]), float(center_rc[0])
    axis = np.array([math.cos(angle_rad), math.sin(angle_rad)])  # (x=col, y=row) of (d_col, d_row)
    across = np.array([-axis[1], axis[0]])
    center = np.array([cx, cy])
    strips = []
    for sign in (-1.0, 1.0):
        pad_c = center + sign * (opening_px / 2) * axis
        a, b = (pad_depth_px / 2) * axis, (pad_width_px / 2) * across
        corners = [pad_c - a - b, pad_c + a - b, pad_c + a + b, pad_c - a + b, pad_c - a - b]
        strips.append(np.array(corners, dtype=np.float32))
    jaw = np.array([center - (opening_px / 2) * axis, center + (opening_px / 2) * axis], dtype=np.float32)
    strips.append(jaw)
    return strips
