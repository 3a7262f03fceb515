"""The one pixel convention of the project (docs/REFERENCE.md §0-1).

The heightmap is indexed ``[row, col]``; row follows world **x**, column follows world **y**.
A pixel's world point is its cell corner: ``x = x_min + pix_size * row``, ``y = y_min + pix_size * col``
(no half-pixel offset, as in the reference). Every other module converts through these functions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Workspace:
    """Square tabletop workspace and its heightmap grid.

    Attributes:
        bounds: ((x_min, x_max), (y_min, y_max), (z_min, z_max)), metres, world frame.
        pix_size: metres per heightmap pixel.
    """

    bounds: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] = (
        (0.276, 0.724),
        (-0.224, 0.224),
        (-0.0001, 0.4),
    )
    pix_size: float = 0.002

    @property
    def shape(self) -> tuple[int, int]:
        """Heightmap size (rows, cols) in pixels."""
        (x0, x1), (y0, y1), _ = self.bounds
        return (round((x1 - x0) / self.pix_size), round((y1 - y0) / self.pix_size))

    @property
    def center(self) -> tuple[float, float]:
        """Workspace centre (x, y), metres, world frame."""
        (x0, x1), (y0, y1), _ = self.bounds
        return ((x0 + x1) / 2, (y0 + y1) / 2)

    @property
    def table_z(self) -> float:
        """Height of the table surface (the lower z bound), metres."""
        return self.bounds[2][0]

    def pix_to_world(self, rc: np.ndarray | tuple[float, float]) -> np.ndarray:
        """Pixels (row, col), float allowed, ``[..., 2]`` -> world (x, y) metres, same shape."""
        rc = np.asarray(rc, dtype=float)
        origin = np.array([self.bounds[0][0], self.bounds[1][0]])
        return origin + self.pix_size * rc

    def world_to_pix(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray:
        """World (x, y) metres ``[..., 2]`` -> integer pixels (row, col) by flooring (may be outside)."""
        return np.floor(self.world_to_pix_float(xy)).astype(int)

    def world_to_pix_float(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray:
        """World (x, y) metres ``[..., 2]`` -> continuous pixel coordinates (row, col)."""
        xy = np.asarray(xy, dtype=float)
        origin = np.array([self.bounds[0][0], self.bounds[1][0]])
        return (xy - origin) / self.pix_size

    def contains_xy(self, xy: np.ndarray | tuple[float, float]) -> np.ndarray | bool:
        """True where world (x, y) metres lies inside the workspace square (bounds inclusive)."""
        xy = np.asarray(xy, dtype=float)
        (x0, x1), (y0, y1), _ = self.bounds
        inside = (xy[..., 0] >= x0) & (xy[..., 0] <= x1) & (xy[..., 1] >= y0) & (xy[..., 1] <= y1)
        return bool(inside) if inside.ndim == 0 else inside

    def pix_in_image(self, rc: np.ndarray | tuple[int, int]) -> bool:
        """True when integer pixel (row, col) lies on the heightmap."""
        r, c = int(rc[0]), int(rc[1])
        h, w = self.shape
        return 0 <= r < h and 0 <= c < w


WORKSPACE = Workspace()
"""The paper's workspace: 0.448 m square centred at (0.5, 0), 224x224 pixels of 2 mm."""


def image_angle(direction_rc: np.ndarray | tuple[float, float]) -> float:
    """Angle of a pixel direction (d_row, d_col) in radians, OpenCV image plane (x = col, y = row).

    ``atan2(d_row, d_col)``: 0 points to +col ("right"), pi/2 to +row ("down" on screen).
    """
    return float(np.arctan2(direction_rc[0], direction_rc[1]))
