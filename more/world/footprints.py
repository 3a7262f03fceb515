"""Block footprints in the world's x-y plane (metres): each block's convex parts (its ``geometry``)
turned by its yaw, and exact polygon distances between unions of them. Shared by the case checks
(``more.world.cases``), the generators (``more.world.arrangements``) and perception (``more.robot``)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import cv2
import numpy as np

from more.world.blocks import SHAPES, BlockShape


class Placed(Protocol):
    """A block at a pose, all a footprint needs; ``more.world.cases.CaseObject`` is one. Structural, so
    that the case module can use footprints without footprints knowing cases."""

    @property
    def shape(self) -> str:
        """Shape name (a key of ``blocks.SHAPES`` for a library block)."""
        ...

    @property
    def geometry(self) -> BlockShape:
        """The block's shape."""
        ...

    @property
    def position(self) -> tuple[float, float, float]:
        """Centre (x, y, z), metres, world frame."""
        ...

    @property
    def euler(self) -> tuple[float, float, float]:
        """(roll, pitch, yaw), radians, PyBullet fixed-axis XYZ."""
        ...


def _ccw(part: Sequence[Sequence[float]]) -> np.ndarray:
    q = np.asarray(part, dtype=float)
    twice_area = np.dot(q[:, 0], np.roll(q[:, 1], -1)) - np.dot(q[:, 1], np.roll(q[:, 0], -1))
    return q if twice_area > 0 else q[::-1].copy()


LOCAL_PARTS = {name: [_ccw(p) for p in s.parts] for name, s in SHAPES.items()}
RADIUS = {n: max(float(np.hypot(p[:, 0], p[:, 1]).max()) for p in ps) for n, ps in LOCAL_PARTS.items()}


def local_parts(shape: str | BlockShape) -> list[np.ndarray]:
    """The convex CCW parts of a library shape (by name) or of any ``BlockShape``, object frame."""
    if isinstance(shape, str):
        return LOCAL_PARTS[shape]
    return LOCAL_PARTS[shape.name] if SHAPES.get(shape.name) == shape else [_ccw(p) for p in shape.parts]


def radius(shape: str | BlockShape) -> float:
    """The largest distance of a footprint vertex from the shape's origin, metres."""
    return max(float(np.hypot(p[:, 0], p[:, 1]).max()) for p in local_parts(shape))


def parts_at(shape: str | BlockShape, x: float, y: float, yaw: float) -> list[np.ndarray]:
    """The convex CCW parts of ``shape`` (a library name or a ``BlockShape``) centred at (x, y), metres,
    turned by ``yaw`` radians."""
    c, s = math.cos(yaw), math.sin(yaw)
    return [p @ np.array([[c, s], [-s, c]]) + (x, y) for p in local_parts(shape)]


def _rotation(euler: Sequence[float]) -> np.ndarray:
    """``[3, 3]`` rotation of PyBullet's fixed-axis X, Y, Z Euler angles: Rz(yaw) Ry(pitch) Rx(roll)."""
    (cr, sr), (cp, sp), (cy, sy) = ((math.cos(a), math.sin(a)) for a in euler)
    return (np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]]) @ np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
            @ np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]]))


def upright(obj: Placed, tolerance: float = 0.1) -> bool:
    """The block stands on its top or bottom face (within ``tolerance`` radians): its footprint is exact."""
    return abs(_rotation(obj.euler)[2, 2]) > math.cos(tolerance)


def footprint(obj: Placed) -> list[np.ndarray]:
    """Footprint: convex CCW parts ``[n_i, 2]``, world x, y in metres, of a block standing on its bottom
    face or, turned over (roll or pitch pi), on its top face (then mirrored). For a block tipped on a
    side (``upright`` False) it is the yaw-turned footprint, not the block's outline."""
    if not upright(obj) or _rotation(obj.euler)[2, 2] > 0:
        return parts_at(obj.geometry, obj.position[0], obj.position[1], obj.euler[2])
    flat = _rotation(obj.euler)[:2, :2]  # a reflection: the part order turns clockwise, so reverse it
    return [(part @ flat.T)[::-1] + obj.position[:2] for part in local_parts(obj.geometry)]


class Soup(NamedTuple):
    """Edges ``a[j] -> b[j]`` of convex CCW parts, one part after the other from ``starts``, and one point
    inside each object (its centre: every block's bbox centre lies in its own footprint)."""

    a: np.ndarray
    b: np.ndarray
    starts: np.ndarray
    centres: np.ndarray


def soup(parts: list[np.ndarray], centres: Sequence[Sequence[float]]) -> Soup:
    starts = np.cumsum([0] + [len(p) for p in parts[:-1]])
    b = np.concatenate([np.roll(p, -1, axis=0) for p in parts])
    return Soup(np.concatenate(parts), b, starts, np.asarray(centres, dtype=float).reshape(-1, 2))


def _point_edge_distance(p: np.ndarray, s: Soup) -> float:
    d = s.b - s.a
    t = np.clip(np.einsum("pmk,mk->pm", p[:, None] - s.a, d) / np.einsum("mk,mk->m", d, d), 0.0, 1.0)
    gap = p[:, None] - s.a - t[..., None] * d
    return float(np.sqrt(np.einsum("pmk,pmk->pm", gap, gap).min()))


def _contains_any(s: Soup, p: np.ndarray) -> bool:
    d, r = s.b - s.a, p[:, None] - s.a
    right_of_edge = d[:, 0] * r[..., 1] - d[:, 1] * r[..., 0] < 0
    return bool((~np.logical_or.reduceat(right_of_edge, s.starts, axis=1)).any())


def _edges_cross(s: Soup, t: Soup) -> bool:
    def side(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        return (b - a)[..., 0] * (c - a)[..., 1] - (b - a)[..., 1] * (c - a)[..., 0]

    a, b, c, d = s.a[:, None], s.b[:, None], t.a[None], t.b[None]
    return bool(((side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)).any())


def distance(s: Soup, t: Soup) -> float:
    # Disjoint unions of convex parts are closest at a vertex of one and an edge of the other; edges inside
    # a union (between parts of the concave block) are never nearer than its outline, so they do no harm.
    if _edges_cross(s, t) or _contains_any(s, t.centres) or _contains_any(t, s.centres):
        return 0.0
    return min(_point_edge_distance(s.a, t), _point_edge_distance(t.a, s))


def footprint_distance(a: Placed, b: Placed) -> float:
    """Distance between the upright footprints of two objects, metres; 0 when they touch or overlap."""
    return distance(soup(footprint(a), [a.position[:2]]), soup(footprint(b), [b.position[:2]]))


@dataclass(frozen=True)
class Overlap:
    """How two footprints interpenetrate. depth: twice the radius of the largest disc inside both,
    metres (two blocks pushed d into each other along an axis give d); share: the overlap's area over
    the smaller footprint's (0 to 1)."""

    depth: float
    share: float


def _masks(pa: list[np.ndarray], pb: list[np.ndarray], resolution: float) -> tuple[np.ndarray, np.ndarray]:
    """Both footprints (world parts) on one grid of ``resolution`` metres around them."""
    points = np.concatenate(pa + pb)
    lo = points.min(axis=0) - 2 * resolution
    size = np.ceil((points.max(axis=0) + 2 * resolution - lo) / resolution).astype(int)

    def mask(parts: list[np.ndarray]) -> np.ndarray:
        m = np.zeros((size[1], size[0]), np.uint8)
        for part in parts:
            cv2.fillConvexPoly(m, np.round((part - lo) / resolution).astype(np.int32), 1)
        return m

    return mask(pa), mask(pb)


def iou(pa: list[np.ndarray], pb: list[np.ndarray], resolution: float = 2.5e-4) -> float:
    """Intersection over union of two footprints given as world parts (``footprint``, ``parts_at``),
    rasterised at ``resolution`` metres."""
    ma, mb = _masks(pa, pb, resolution)
    union = int((ma | mb).sum())
    return float((ma & mb).sum()) / union if union else 0.0


def centroid(parts: list[np.ndarray]) -> np.ndarray:
    """Area centroid (x, y) of a footprint of non-overlapping convex parts, metres."""
    total, moment = 0.0, np.zeros(2)
    for q in parts:
        x, y = q[:, 0], q[:, 1]
        cross = x * np.roll(y, -1) - np.roll(x, -1) * y
        a = 0.5 * float(cross.sum())
        total += a
        moment += np.array([float(((x + np.roll(x, -1)) * cross).sum()),
                            float(((y + np.roll(y, -1)) * cross).sum())]) / 6
    return moment / total


def overlap(a: Placed, b: Placed, resolution: float = 2.5e-4) -> Overlap:
    """The overlap of the footprints of ``a`` and ``b`` (``Overlap(0, 0)`` when they are disjoint),
    rasterised at ``resolution`` metres, so exact to about that."""
    pa, pb = footprint(a), footprint(b)
    if distance(soup(pa, [a.position[:2]]), soup(pb, [b.position[:2]])) > 0.0:
        return Overlap(0.0, 0.0)
    ma, mb = _masks(pa, pb, resolution)
    both = ma & mb
    if not both.any():
        return Overlap(0.0, 0.0)
    depth = 2.0 * float(cv2.distanceTransform(both, cv2.DIST_L2, 5).max()) * resolution
    return Overlap(depth, float(both.sum()) / float(min(ma.sum(), mb.sum())))
