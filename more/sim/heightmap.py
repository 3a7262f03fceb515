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
            hull = cv2.convexHull(rc[:, ::-1].astype(np.float32))[:, 0, :]  # OpenCV wants (x=col, y=row)
            # fillPoly also paints every cell its outline touches, which grows a shape by about half a
            # cell on each side (+13 % area for a cube); draw the outline half a cell inside instead.
            hull = _inset(hull.astype(float), 0.5)
            pts = np.round(hull * (1 << _SHIFT)).astype(np.int32)
            polys.append((top, pts, b))
    polys.sort(key=lambda t: t[0])
    height = np.zeros((h, w), np.float32)
    seg = np.zeros((h, w), np.int32)
    color = np.zeros((h, w, 3), np.uint8)
    for top, hull, b in polys:
        cv2.fillPoly(height, [hull], float(top), lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.fillPoly(seg, [hull], int(b.label), lineType=cv2.LINE_8, shift=_SHIFT)
        cv2.fillPoly(color, [hull], tuple(int(c) for c in b.rgb), lineType=cv2.LINE_8, shift=_SHIFT)
    return Observation(color=color, height=height, seg=seg, target_label=target_label)


def _inset(poly: np.ndarray, d: float) -> np.ndarray:
    """A convex polygon ``[n, 2]`` (any orientation) with every edge moved inward by ``d``."""
    if len(poly) < 3:
        return poly
    centre = poly.mean(axis=0)
    edges = np.roll(poly, -1, axis=0) - poly
    normals = np.stack([edges[:, 1], -edges[:, 0]], axis=1)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    # orient each normal to point inward
    normals *= np.where(np.einsum("ij,ij->i", normals, centre - poly) < 0, -1.0, 1.0)[:, None]
    n_prev, n_next = np.roll(normals, 1, axis=0), normals  # edges (i-1, i) and (i, i+1) meet at vertex i
    denom = np.maximum(1.0 + np.einsum("ij,ij->i", n_prev, n_next), 0.2)
    moved = poly + d * (n_prev + n_next) / denom[:, None]
    # a sliver thinner than 2d would turn inside out: fall back to shrinking toward the centre
    span = np.ptp(poly, axis=0).min()
    return moved if span > 4 * d else centre + (poly - centre) * max(0.0, 1 - 2 * d / max(span, 1e-9))
