"""Heightmap by rasterising the known block geometry (the fast path, DESIGN §3).

Each convex part of each block is transformed to the world, its vertices projected on the table,
and the convex hull filled at the part's highest vertex. Parts are painted from the lowest top to
the highest, so the highest surface wins as in the reference's point-cloud binning (§4 step 5).
A tilted block gets a flat top at its highest point: an over-estimate on slanted faces only.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from more.sim.blocks import BlockShape
from more.sim.observation import Observation
from more.sim.workspace import WORKSPACE, Workspace

_SHIFT = 4  # fillPoly sub-pixel bits: vertices at 1/16 px


@dataclass(frozen=True)
class PlacedBlock:
    """A block at a pose, for rasterising.

    Attributes:
        shape: its geometry. label: seg label (k + 1 for the case's k-th object).
        position: (x, y, z) metres, world. rotation: 3x3 world-from-object rotation matrix.
        rgb: colour, 0-255.
    """

    shape: BlockShape
    label: int
    position: np.ndarray
    rotation: np.ndarray
    rgb: tuple[int, int, int]


def rasterise(blocks: Sequence[PlacedBlock], target_label: int = 1,
              workspace: Workspace = WORKSPACE) -> Observation:
    """Top-down colour, height (m above the table) and seg images of ``blocks``."""
    h, w = workspace.shape
    table = workspace.table_z
    polys = []
    for b in blocks:
        for verts in b.shape.part_vertices():
            world = verts @ b.rotation.T + b.position
            top = float(world[:, 2].max()) - table
            if top <= 0:
                continue
            rc = workspace.world_to_pix_float(world[:, :2]) - 0.5  # cell centres sit at integer coords
            pts = np.round(rc[:, ::-1] * (1 << _SHIFT)).astype(np.int32)  # OpenCV wants (x=col, y=row)
            hull = cv2.convexHull(pts)
            polys.append((top, hull, b))
    polys.sort(key=lambda t: t[0])
    height = np.zeros((h, w), np.float32)
    seg = np.zeros((h, w), np.int32)
    color = np.zeros((h, w, 3), np.uint8)
    for top, hull, b in polys:
        cv2.fillPoly(height, [hull], float(top), lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.fillPoly(seg, [hull], int(b.label), lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.fillPoly(color, [hull], tuple(int(c) for c in b.rgb), lineType=cv2.LINE_8, shift=_SHIFT)
    return Observation(color=color, height=height, seg=seg, target_label=target_label)
