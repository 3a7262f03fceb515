"""The six block shapes of the paper, built procedurally (docs/REFERENCE.md §2).

Each block is a 4.5 cm tall prism described by convex footprint parts in its object frame (metres,
x/y as in the reference meshes, origin at the bounding-box centre, which is also the centre of mass
as in the reference). The same parts feed the collision shapes and the heightmap rasteriser, so the
picture and the physics cannot disagree. The concave block is a compound of convex parts so its notch
exists in collision.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cache

import cv2
import numpy as np

BLOCK_HEIGHT = 0.045
"""Height of every block, metres."""

CYLINDER_RADIUS = 0.022
CYLINDER_SIDES = 32
"""The reference cylinder mesh is a 32-gon of radius 2.2 cm."""

# Concave footprint (docs/REFERENCE.md §2): a 9 x 4.5 cm bar with a notch in its +y side, 4.9 cm wide
# at the edge, 1.9 cm at its floor, 2.2 cm deep. Split into three convex parts: the strip below the
# notch floor and the two ends. Each notch wall is made straight (the reference's wall bends by at
# most 3.6 mm): the reference's 6 hulls cost 7 convex-vs-convex tests per contact, 2.3x the physics
# time of these 3 in a 10-block scene.
_NOTCH_FLOOR_Y = 0.0005
_CONCAVE_PARTS = (
    ((-0.0451, -0.0225), (0.0451, -0.0225), (0.0451, _NOTCH_FLOOR_Y), (-0.0451, _NOTCH_FLOOR_Y)),
    ((0.0094, _NOTCH_FLOOR_Y), (0.0451, _NOTCH_FLOOR_Y), (0.0451, 0.0225), (0.0245, 0.0225)),
    ((-0.0451, _NOTCH_FLOOR_Y), (-0.0094, _NOTCH_FLOOR_Y), (-0.0245, 0.0225), (-0.0451, 0.0225)),
)
_CONCAVE_OUTLINE = (
    (-0.0451, -0.0225), (0.0451, -0.0225), (0.0451, 0.0225), (0.0245, 0.0225),
    (0.0094, _NOTCH_FLOOR_Y), (-0.0094, _NOTCH_FLOOR_Y), (-0.0245, 0.0225), (-0.0451, 0.0225),
)
HALF_CYLINDER_RADIUS = 0.0225
"""testo06 uses ``half-cylinder.urdf``, which the reference facts do not measure: taken as a half
disc of radius 2.25 cm (bbox 2.25 x 4.5 cm, like the half-cube), flat side at -x, origin at the bbox
centre."""


def _rect(sx: float, sy: float) -> tuple[tuple[float, float], ...]:
    return ((-sx / 2, -sy / 2), (sx / 2, -sy / 2), (sx / 2, sy / 2), (-sx / 2, sy / 2))


def _ngon(radius: float, sides: int) -> tuple[tuple[float, float], ...]:
    a = 2 * np.pi * np.arange(sides) / sides
    return tuple((float(radius * np.cos(t)), float(radius * np.sin(t))) for t in a)


def _half_disc(radius: float, sides: int) -> tuple[tuple[float, float], ...]:
    a = np.linspace(-np.pi / 2, np.pi / 2, sides + 1)
    return tuple((float(radius * np.cos(t) - radius / 2), float(radius * np.sin(t))) for t in a)


@dataclass(frozen=True)
class BlockShape:
    """One block type.

    Attributes:
        name: shape name as in case files without ``.urdf`` (``cube``, ``concave``, ...).
        parts: convex footprint polygons, object frame, metres; counter-clockwise vertex lists.
        height: prism height along object z, metres.
        kind: ``box`` (one rectangular part), ``cylinder`` or ``mesh`` (collision from a convex mesh
            per part).
        outline: the union of several parts as one (non-convex) polygon; None for one part.
    """

    name: str
    parts: tuple[tuple[tuple[float, float], ...], ...]
    height: float = BLOCK_HEIGHT
    kind: str = "mesh"
    outline: tuple[tuple[float, float], ...] | None = None

    @property
    def footprint(self) -> tuple[tuple[float, float], ...]:
        """Outline of the upright footprint (the union of ``parts``), counter-clockwise, metres."""
        return self.outline if self.outline is not None else self.parts[0]

    @property
    def half_extents(self) -> np.ndarray:
        """Half size of the bounding box (x, y, z), metres, object frame."""
        pts = np.concatenate([np.asarray(p) for p in self.parts])
        return np.array([*(np.abs(pts).max(axis=0)), self.height / 2])

    @property
    def footprint_area(self) -> float:
        """Area of the upright footprint, m^2 (sum of the convex parts)."""
        total = 0.0
        for part in self.parts:
            q = np.asarray(part)
            x, y = q[:, 0], q[:, 1]
            total += 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))
        return total

    def scaled(self, sx: float, sy: float) -> BlockShape:
        """The same block stretched by ``sx`` along object x and ``sy`` along y (a cylinder by their
        mean, so it stays round), keeping its name: the robot stage's reality has blocks a few mm off
        their nominal models."""
        if self.kind == "cylinder":
            sx = sy = (sx + sy) / 2
        parts = tuple(tuple((float(x * sx), float(y * sy)) for x, y in part) for part in self.parts)
        outline = None if self.outline is None else tuple((float(x * sx), float(y * sy)) for x, y in self.outline)
        return BlockShape(self.name, parts, self.height, self.kind, outline)

    def part_vertices(self) -> list[np.ndarray]:
        """3D vertices of each convex part (``[n_i, 3]``, metres, object frame): the prism corners."""
        h = self.height / 2
        out = []
        for part in self.parts:
            q = np.asarray(part, dtype=float)
            lo = np.column_stack([q, np.full(len(q), -h)])
            hi = np.column_stack([q, np.full(len(q), h)])
            out.append(np.vstack([lo, hi]))
        return out


SHAPES: dict[str, BlockShape] = {
    s.name: s
    for s in (
        BlockShape("cube", (_rect(0.045, 0.045),), kind="box"),
        BlockShape("half-cube", (_rect(0.0225, 0.045),), kind="box"),
        BlockShape("rect", (_rect(0.045, 0.09),), kind="box"),
        BlockShape("triangle", (((0.0225, -0.045), (0.0225, 0.045), (-0.0225, 0.0)),)),
        BlockShape("cylinder", (_ngon(CYLINDER_RADIUS, CYLINDER_SIDES),), kind="cylinder"),
        BlockShape("concave", _CONCAVE_PARTS, outline=_CONCAVE_OUTLINE),
        BlockShape("half-cylinder", (_half_disc(HALF_CYLINDER_RADIUS, 16),)),
    )
}
"""The six shapes by name, plus the half-cylinder that one simple paper case uses."""

GENERATED_SHAPES = ("concave", "cube", "cylinder", "half-cube", "rect", "triangle")
"""The paper's six block types: what generated cases are made of."""

PALETTE: tuple[tuple[int, int, int], ...] = (
    (78, 121, 167),  # 0 blue: the target colour
    (89, 161, 79),
    (156, 117, 95),
    (242, 142, 43),
    (237, 201, 72),
    (186, 176, 172),
    (255, 87, 89),
    (176, 122, 161),
    (118, 183, 178),
    (255, 157, 167),
)
"""Object colours, RGB 0-255, reference order (docs/REFERENCE.md §2)."""

TARGET_RGB = PALETTE[0]
"""Blue marks the target."""


def outline_of(parts: Sequence[Sequence[tuple[float, float]]],
               resolution: float = 1e-4) -> tuple[tuple[float, float], ...]:
    """The outline of the union of convex ``parts`` (metres) as one counter-clockwise polygon, traced
    on a ``resolution`` grid (so exact to about it): what the heightmap draws of a non-convex block.
    The parts must touch (one connected footprint)."""
    pts = np.concatenate([np.asarray(p, float) for p in parts])
    lo = pts.min(axis=0) - 4 * resolution
    size = np.ceil((pts.max(axis=0) + 4 * resolution - lo) / resolution).astype(int)
    mask = np.zeros((size[1], size[0]), np.uint8)
    for part in parts:
        cv2.fillConvexPoly(mask, np.round((np.asarray(part, float) - lo) / resolution).astype(np.int32), 1)
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if len(contours) != 1:
        raise ValueError(f"the {len(parts)} parts make {len(contours)} separate footprints, not one")
    poly = cv2.approxPolyDP(contours[0], 1.0, True)[:, 0, :].astype(float) * resolution + lo
    x, y = poly[:, 0], poly[:, 1]
    if float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) < 0:
        poly = poly[::-1]
    return tuple((float(a), float(b)) for a, b in poly)


def _distinct(part: Sequence[tuple[float, float]], tolerance: float = 1e-7) -> tuple[tuple[float, float], ...]:
    """A polygon's vertices without repeats (one within ``tolerance`` of the one before it, cyclically):
    a zero-length edge has no direction, which the footprint distances divide by."""
    out: list[tuple[float, float]] = []
    for x, y in part:
        if not out or math.hypot(x - out[-1][0], y - out[-1][1]) > tolerance:
            out.append((float(x), float(y)))
    while len(out) > 1 and math.hypot(out[0][0] - out[-1][0], out[0][1] - out[-1][1]) <= tolerance:
        out.pop()
    if len(out) < 3:
        raise ValueError(f"a part of {len(out)} distinct vertices: {list(part)}")
    return tuple(out)


def custom_shape(name: str, parts: Sequence[Sequence[tuple[float, float]]], height: float) -> BlockShape:
    """A prism of one's own (a case file's ``shape`` line, a generated novel object): convex CCW
    ``parts`` (object frame, metres), ``height`` metres, collision from a mesh per part; several parts
    get their union's outline (``outline_of``)."""
    parts = tuple(_distinct(part) for part in parts)
    outline = outline_of(parts) if len(parts) > 1 else None
    return BlockShape(name, parts, float(height), "mesh", outline)


def shape_from_file_name(name: str) -> BlockShape:
    """``cube.urdf`` or ``cube`` -> the shape; raises ``KeyError`` for an unknown shape."""
    key = name[:-5] if name.endswith(".urdf") else name
    return SHAPES[key]


@cache
def mesh_obj_text(shape: BlockShape | str) -> str:
    """Wavefront OBJ text with one ``o`` group per convex part, for PyBullet's compound mesh loader."""
    shape = SHAPES[shape] if isinstance(shape, str) else shape
    lines = [f"# {shape.name}: {len(shape.parts)} convex parts, generated by more.world.blocks"]
    offset = 1
    for i, verts in enumerate(shape.part_vertices()):
        n = len(verts) // 2
        lines.append(f"o part{i}")
        lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in verts]
        lines.append("f " + " ".join(str(offset + k) for k in reversed(range(n))))
        lines.append("f " + " ".join(str(offset + n + k) for k in range(n)))
        for k in range(n):
            a, b = k, (k + 1) % n
            lines.append(f"f {offset + a} {offset + b} {offset + n + b} {offset + n + a}")
        offset += 2 * n
    return "\n".join(lines) + "\n"
