"""Heightmap by rasterising the known block geometry (the fast path, docs/DESIGN.md §3).

An upright block (or one upside down) fills its footprint outline at its top height. A tilted one
fills, per convex part, the hull of the part's projected corners at the part's highest corner: a
flat top, an over-estimate on slanted faces only. Polygons are painted from the lowest top to the
highest, so the highest surface wins as in the reference's point-cloud binning (§4 step 5).
OpenCV's fillPoly also paints every cell an outline touches, which grows a shape by about half a
cell on each side (+13 % area for a cube), so outlines are drawn half a cell inside.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from more.world.blocks import BlockShape
from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace

_SHIFT = 4  # fillPoly sub-pixel bits: vertices at 1/16 px
_UPRIGHT = 0.999  # |cos tilt| above which a block is drawn by its footprint outline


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
        if abs(b.rotation[2, 2]) > _UPRIGHT:
            outline = np.asarray(b.shape.footprint, float)
            xy = outline @ b.rotation[:2, :2].T + b.position[:2]
            top = b.position[2] + 0.5 * b.shape.height * abs(b.rotation[2, 2]) - table
            outlines = [(top, xy)]
        else:
            outlines = []
            for verts in b.shape.part_vertices():
                world = verts @ b.rotation.T + b.position
                hull = cv2.convexHull(world[:, :2].astype(np.float32))[:, 0, :].astype(float)
                outlines.append((float(world[:, 2].max()) - table, hull))
        for top, xy in outlines:
            if top <= 0:
                continue
            rc = workspace.world_to_pix_float(xy) - 0.5  # cell centres sit at integer coordinates
            inset = _inset(rc[:, ::-1], 0.5)  # OpenCV wants (x = col, y = row)
            polys.append((top, np.round(inset * (1 << _SHIFT)).astype(np.int32), b))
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
    """A simple polygon ``[n, 2]`` (either orientation, convex or not) with every edge moved inward by
    ``d``; a polygon thinner than ``4 d`` is shrunk toward its centre instead, so it cannot invert."""
    if len(poly) < 3:
        return poly
    x, y = poly[:, 0], poly[:, 1]
    signed_area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    span = float(np.ptp(poly, axis=0).min())
    if span <= 4 * d or signed_area == 0:
        centre = poly.mean(axis=0)
        return centre + (poly - centre) * max(0.0, 1 - 2 * d / max(span, 1e-9))
    edges = np.roll(poly, -1, axis=0) - poly
    # left normal of each edge; it points inside for a counter-clockwise (positive area) polygon
    normals = np.stack([-edges[:, 1], edges[:, 0]], axis=1) * np.sign(signed_area)
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-12)
    n_prev, n_next = np.roll(normals, 1, axis=0), normals  # the two edges meeting at each vertex
    denom = np.maximum(1.0 + np.einsum("ij,ij->i", n_prev, n_next), 0.2)
    return poly + d * (n_prev + n_next) / denom[:, None]
