"""Novel objects: seeded prisms outside the paper's six shapes (random convex polygons, L, T and notched
bars, cylinders and ellipses of other sizes), their tight arrangements around a target, and a cached
suite of such arrangements filtered harder than the hard suite (``suites.two_push_filter``: no single
push frees the target), every odd one with its target by the table's edge as in the hard suite.

Every shape is a ``blocks.custom_shape`` (declared in its case file by a ``shape`` line), 3-6 cm tall,
its origin at the area centroid, which lies inside the footprint; its narrowest width is at most
``MAX_WIDTH`` (the gripper's pads open 8.1 cm apart, and the analytic grasp's fingers stand 3.8 cm
either side of the grasp centre), at least ``MIN_WIDTH``.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import numpy as np

from more.infra.fanout import Fanout
from more.world.analytic_grasp import AnalyticGrasp
from more.world.arrangements import (
    EDGE,
    EDGE_MARGIN,
    MARGIN,
    _clearance,
    _Crowded,
    _inside,
    _retry,
    _yaw,
    rest_z,
    target_xy,
)
from more.world.blocks import CYLINDER_RADIUS, PALETTE, BlockShape, custom_shape
from more.world.cases import Case, CaseObject, ccw, load_dir
from more.world.footprints import footprint_distance, parts_at, radius
from more.world.suites import GENERATOR_VERSION, two_push_filter, write_suite
from more.world.world import World

NOVEL_KINDS = ("convex", "L", "T", "notched", "cylinder", "ellipse")
"""The novel object families (``novel_shape``)."""
HEIGHTS = (0.03, 0.06)
"""Novel prisms are this tall, metres (uniform)."""
MAX_WIDTH = 0.06
"""Largest narrowest width of a novel footprint, metres: it fits the gripper's opening."""
MIN_WIDTH = 0.018
"""Smallest narrowest width of a novel footprint, metres."""
AREAS = (6e-4, 5e-3)
"""Footprint areas of novel shapes, m^2 (the paper's half-cube has 10 cm^2, its rect 40.5 cm^2)."""
ROUND_SIDES = 24
"""Sides of a cylinder's or an ellipse's polygon (at most ``cases.PART_VERTICES[1]``)."""
NOVEL_VERSION = 4
"""Bump when the novel shapes or their packing change, so cached novel suites are regenerated."""
MAX_OBJECTS = len(PALETTE)
"""At most one object per palette colour."""
OBJECTS = (8, 10)
"""Objects per case of ``novel_suite`` (uniform, inclusive)."""

Rng = np.random.Generator
Parts = list[list[tuple[float, float]]]

_GAPS = (0.001, 0.004)  # gap (m) each neighbour keeps from what it slides against, as in generate_adversarial
_RING = 4  # the first neighbours slide against the target itself (generate_adversarial: 3)
_ATTEMPTS = 200  # rays tried per object before a layout is abandoned
_CONTACT_TOL = 1e-4  # a sliding object stops within this distance (m) above its gap
_CHOICES = 4  # placements found per neighbour; the one that hems in most of the target's outline is kept
_ENCLOSE = 0.01  # an outline point this close (m) to a neighbour is hemmed in (Packing.enclosed)
_CENTRE_INSET = 0.002  # the area centroid lies this far (m) inside the footprint
_SALT = 7253  # keeps novel cases' random streams apart from the other generators' (seed, index)


# --- shapes ------------------------------------------------------------------------------------------

def _area_centroid(parts: Sequence[Sequence[tuple[float, float]]]) -> tuple[float, float, float]:
    """(area, cx, cy) of the union of disjoint convex CCW parts."""
    total, mx, my = 0.0, 0.0, 0.0
    for part in parts:
        q = np.asarray(part, float)
        x, y, xn, yn = q[:, 0], q[:, 1], np.roll(q[:, 0], -1), np.roll(q[:, 1], -1)
        cross = x * yn - xn * y
        a = float(cross.sum()) / 2
        total += a
        mx += float(((x + xn) * cross).sum()) / 6
        my += float(((y + yn) * cross).sum()) / 6
    return total, mx / total, my / total


def _hull(points: np.ndarray) -> np.ndarray:
    """Convex hull, counter-clockwise, collinear points dropped (Andrew's monotone chain)."""
    pts = sorted(map(tuple, np.asarray(points, float)))

    def half(seq: list) -> list:
        out: list = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 1e-12:
                out.pop()
            out.append(p)
        return out

    lower, upper = half(pts), half(pts[::-1])
    return np.array(lower[:-1] + upper[:-1])


def width(shape: BlockShape) -> float:
    """The footprint's narrowest width, metres: the least distance between two parallel lines that
    hold it (for a convex polygon, one of them lies along an edge)."""
    h = _hull(np.concatenate([np.asarray(p, float) for p in shape.parts]))
    best = math.inf
    for i in range(len(h)):
        d = h[(i + 1) % len(h)] - h[i]
        normal = np.array([-d[1], d[0]]) / math.hypot(*d)
        best = min(best, float(np.abs((h - h[i]) @ normal).max()))
    return best


def _centre_depth(parts: Sequence[np.ndarray]) -> float:
    """How far the origin lies inside the union of convex CCW ``parts`` (m; negative: outside all)."""
    best = -math.inf
    for q in parts:
        d = np.roll(q, -1, axis=0) - q
        signed = (d[:, 0] * -q[:, 1] - d[:, 1] * -q[:, 0]) / np.hypot(d[:, 0], d[:, 1])
        best = max(best, float(signed.min()))
    return best


def _rect(x0: float, y0: float, x1: float, y1: float) -> list[tuple[float, float]]:
    return [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]


def _polygon(rng: Rng) -> Parts:
    n = int(rng.integers(4, 9))
    angles = 2 * math.pi * (np.arange(n) + rng.uniform(-0.35, 0.35, n)) / n
    r = rng.uniform(0.02, 0.04) * rng.uniform(0.75, 1.0, n)
    squash = rng.uniform(0.6, 1.0)  # elongated as well as round ones
    return [[tuple(v) for v in _hull(np.column_stack([r * np.cos(angles), squash * r * np.sin(angles)]))]]


def _bar(rng: Rng, kind: str) -> Parts:
    """L, T or notched: rectangles that touch, 6-10 cm long, bars 1.8-3 cm wide."""
    length, w, w2 = rng.uniform(0.06, 0.10), rng.uniform(0.018, 0.03), rng.uniform(0.018, 0.03)
    if kind == "L":  # a bar along x and a leg up from its end
        return [_rect(0, 0, length, w), _rect(0, w, w2, rng.uniform(w + 0.015, MAX_WIDTH))]
    if kind == "T":  # a bar across the top of a stem, the stem at most 15 % off centre
        depth = rng.uniform(w + 0.015, MAX_WIDTH)
        c = length * rng.uniform(0.35, 0.65)
        return [_rect(0, depth - w, length, depth), _rect(c - w2 / 2, 0, c + w2 / 2, depth - w)]
    depth, notch = rng.uniform(0.01, 0.022), rng.uniform(0.015, 0.035)  # notched: a strip with two ends up
    start = rng.uniform(0.012, length - notch - 0.012)
    top = w + depth
    return [_rect(0, 0, length, w), _rect(0, w, start, top), _rect(start + notch, w, length, top)]


def _round(rng: Rng, kind: str) -> Parts:
    if kind == "cylinder":  # a radius away from the library cylinder's 2.2 cm
        a = rng.choice([rng.uniform(0.015, CYLINDER_RADIUS - 0.002), rng.uniform(CYLINDER_RADIUS + 0.002, 0.03)])
        b = a
    else:
        a = rng.uniform(0.02, 0.032)
        b = rng.uniform(0.015, 0.8 * a)
    t = 2 * math.pi * np.arange(ROUND_SIDES) / ROUND_SIDES
    return [list(zip((a * np.cos(t)).tolist(), (b * np.sin(t)).tolist(), strict=True))]


def novel_shape(rng: Rng, kind: str, name: str) -> BlockShape:
    """A random prism of family ``kind`` (one of ``NOVEL_KINDS``) named ``name``: drawn from ``rng``
    until its footprint meets the module's limits (area, widths, centroid inside), turned so its
    origin is the area centroid and, for bars, mirrored at random; height uniform in ``HEIGHTS``."""
    if kind not in NOVEL_KINDS:
        raise ValueError(f"novel kind must be one of {NOVEL_KINDS}, got {kind!r}")
    for _ in range(1000):
        parts = _polygon(rng) if kind == "convex" else _round(rng, kind) if kind in ("cylinder", "ellipse") \
            else _bar(rng, kind)
        flip = -1.0 if kind in ("L", "T", "notched") and rng.random() < 0.5 else 1.0
        area, cx, cy = _area_centroid([ccw(p) for p in parts])
        parts = [ccw([(flip * (x - cx), y - cy) for x, y in p]) for p in parts]
        shape = custom_shape(name, parts, rng.uniform(*HEIGHTS))
        across = 2 * radius(shape)
        if (AREAS[0] <= area <= AREAS[1] and MIN_WIDTH <= width(shape) <= MAX_WIDTH
                and (kind != "convex" or (4 <= len(parts[0]) <= 8 and 0.04 <= across <= 0.08))
                and _centre_depth([np.asarray(p) for p in shape.parts]) >= _CENTRE_INSET):
            return shape
    raise RuntimeError(f"no {kind} shape within the limits in 1000 draws")


# --- packing -----------------------------------------------------------------------------------------

class _Obj(NamedTuple):  # a placed novel block: centre (m), yaw (rad), world footprint parts, bounding radius
    shape: BlockShape
    x: float
    y: float
    yaw: float
    parts: list[np.ndarray]
    radius: float


def _put(shape: BlockShape, x: float, y: float, yaw: float, r: float) -> _Obj:
    return _Obj(shape, float(x), float(y), float(yaw), parts_at(shape, x, y, yaw), r)


def _slide_in(placed: list[_Obj], shape: BlockShape, r: float, angle: float, yaw: float, gap: float) -> _Obj | None:
    """Move ``shape`` along the ray from the target at ``angle`` (rad) inwards until it is ``gap`` from
    what is placed; every step is at most the clearance in excess of ``gap``, so nothing is crossed."""
    t = placed[0]
    ux, uy = math.cos(angle), math.sin(angle)
    s = max(math.hypot(p.x - t.x, p.y - t.y) + p.radius for p in placed) + r + gap + 1e-3
    for _ in range(100):
        cand = _put(shape, t.x + s * ux, t.y + s * uy, yaw, r)
        excess = _clearance(cand, placed) - gap
        if excess < _CONTACT_TOL:
            return cand
        s -= excess
    return None


def generate_novel(rng: Rng, n_objects: int, name: str = "novel", target_radius: float = 0.04,
                   margin: float = MARGIN, accept: Callable[[Case], bool] | None = None,
                   max_tries: int = 100, edge: tuple[float, float] | None = None) -> Case:
    """``n_objects`` (1 to ``MAX_OBJECTS``) novel prisms ``n0``, ``n1``... of random kinds packed tight
    round the target ``n0``, which stands within ``target_radius`` (m) of the workspace centre, or with
    ``edge`` = (near, far), that far from a side of the table (``arrangements.target_xy``), as in
    ``arrangements.generate_adversarial``: each neighbour slides in along a ray from the target until
    it is 1-4 mm from what is placed, the first ``_RING`` of them against the target itself; of
    ``_CHOICES`` such placements (rays in its own angular sector first, random yaws) the one that brings
    most of the target's outline within 1 cm of a neighbour is kept (pressed flat against it). Upright
    at half their height plus 1 mm, random yaw, footprints ``margin`` m inside the workspace; the
    target blue, the others distinct palette colours. A layout that finds no room or that ``accept``
    rejects is redrawn from ``rng``; ``RuntimeError`` after ``max_tries``."""
    if not 1 <= n_objects <= MAX_OBJECTS:
        raise ValueError(f"n_objects must be 1 to {MAX_OBJECTS} (one palette colour each), got {n_objects}")

    def build() -> Case:
        kinds = rng.choice(NOVEL_KINDS, size=n_objects)
        shapes = [novel_shape(rng, str(k), f"n{i}") for i, k in enumerate(kinds)]
        radii = [radius(s) for s in shapes]
        target = _put(shapes[0], *target_xy(rng, target_radius, edge), _yaw(rng), radii[0])
        if not _inside(target, margin):
            raise _Crowded
        placed = [target]
        samples = _outline_points(target.shape, target.x, target.y, target.yaw)
        covered = np.zeros(len(samples), bool)
        sectors = rng.permutation(max(n_objects - 1, 1))
        for i, (shape, r) in enumerate(zip(shapes[1:], radii[1:], strict=True)):
            gap = float(rng.uniform(*_GAPS))
            best: tuple[int, _Obj, np.ndarray] | None = None
            found = 0
            for attempt in range(_ATTEMPTS):
                turn = (sectors[i] + rng.random()) / len(sectors) if attempt < 5 else rng.random()
                cand = _slide_in(placed, shape, r, 2 * math.pi * turn, _yaw(rng), gap)
                if (cand is None or not _inside(cand, margin)
                        or (i < _RING and _clearance(cand, [target]) >= gap + _CONTACT_TOL)):
                    continue
                near = _point_distances(samples, cand.parts) <= _ENCLOSE
                gain = int((near & ~covered).sum())
                if best is None or gain > best[0]:
                    best = (gain, cand, near)
                found += 1
                if found == _CHOICES:
                    break
            if best is None:
                raise _Crowded
            placed.append(best[1])
            covered |= best[2]
        others = rng.permutation(np.arange(1, len(PALETTE)))
        colours = [0, *others[: n_objects - 1].tolist()]
        return Case(tuple(CaseObject(p.shape.name, tuple(c / 255 for c in PALETTE[k]),
                                     (p.x, p.y, rest_z(p.shape.height)), (0.0, 0.0, p.yaw), p.shape)
                          for p, k in zip(placed, colours, strict=True)), name=name)

    return _retry(build, accept, max_tries)


def novel_case(seed: int, index: int, accept: Callable[[Case], bool] | None = None, max_tries: int = 400) -> Case:
    """Case ``index`` (``novel-000``...) of the novel suite of ``seed``, from its own generator seeded
    by (seed, index): ``OBJECTS`` objects, ``generate_novel``; every odd case has its target by the
    table's edge, as the hard suite's (``arrangements.EDGE``: within one push of falling off)."""
    rng = np.random.default_rng([seed, _SALT, index])
    n = int(rng.integers(OBJECTS[0], OBJECTS[1] + 1))
    edge = {"edge": EDGE, "margin": EDGE_MARGIN} if index % 2 else {}
    return generate_novel(rng, n, name=f"novel-{index:03d}", accept=accept, max_tries=max_tries, **edge)


# --- the suite ---------------------------------------------------------------------------------------

@dataclass
class _Generator:
    seed: int
    world: World
    accept: Callable[[Case], bool]


def _start_generator(seed: int) -> _Generator:
    world = World()
    return _Generator(seed, world, two_push_filter(world, AnalyticGrasp()))


def _stop_generator(gen: _Generator) -> None:
    gen.world.close()


def _generate_one(gen: _Generator, index: int) -> Case:
    return novel_case(gen.seed, index, accept=gen.accept)


def novel_suite(seed: int, n_cases: int | None = None, folder: str | os.PathLike[str] | None = None,
                workers: int | None = None, *, n: int | None = None) -> list[Case]:
    """``n_cases`` novel cases (``novel_case``), each filtered by ``suites.two_push_filter`` with the
    analytic grasp (a rejected layout is redrawn from the case's own generator, so case i depends on
    (seed, i) alone), generated on ``workers`` local processes (None: one per CPU). Written to
    ``folder`` with a manifest; a folder already holding this suite, or more cases of it, is read back.
    ``n`` is ``n_cases`` under the name ``conf/cases`` nodes give a suite's size (``suites.suite``)."""
    if (n_cases is None) == (n is None) or folder is None:
        raise TypeError("novel_suite needs a folder and one case count: n_cases or n")
    n_cases = int(n_cases if n_cases is not None else n)
    out = Path(folder)
    manifest = {"seed": seed, "novel": n_cases, "generator": GENERATOR_VERSION, "novel_generator": NOVEL_VERSION}
    mpath = out / "manifest.json"
    if mpath.is_file():
        held = json.loads(mpath.read_text())
        if {**held, "novel": n_cases} == manifest and int(held.get("novel", 0)) >= n_cases:
            return load_dir(out)[:n_cases] if n_cases else []
    cases: list[Case] = []
    if n_cases:
        workers = max(1, min(n_cases, workers or os.cpu_count() or 1))
        with Fanout("local", workers).map(_generate_one, range(n_cases), _start_generator, (seed,), _stop_generator,
                                          name=lambda i: f"novel case {i}") as done:
            by_index = dict(done)
        cases = [by_index[i] for i in range(n_cases)]
    write_suite(out, cases, manifest)
    return cases


# --- how tight ---------------------------------------------------------------------------------------

class Packing(NamedTuple):
    """How boxed in a case's target is. enclosed: fraction of the target's outline within ``near`` (m)
    of another footprint; neighbours: objects whose footprint comes within ``around`` (m) of the
    target's; gap: the nearest one's footprint distance (m)."""

    enclosed: float
    neighbours: int
    gap: float


def _point_distances(points: np.ndarray, parts: list[np.ndarray]) -> np.ndarray:
    """Distance of each point to the union of convex CCW ``parts`` (0 inside), metres."""
    best = np.full(len(points), np.inf)
    for q in parts:
        a, d = q, np.roll(q, -1, axis=0) - q
        r = points[:, None] - a
        t = np.clip(np.einsum("pmk,mk->pm", r, d) / np.einsum("mk,mk->m", d, d), 0, 1)
        dist = np.linalg.norm(r - t[..., None] * d, axis=-1).min(axis=1)
        inside = (d[:, 0] * r[..., 1] - d[:, 1] * r[..., 0] >= 0).all(axis=1)
        best = np.minimum(best, np.where(inside, 0.0, dist))
    return best


def _outline_points(shape: BlockShape, x: float, y: float, yaw: float, step: float = 5e-4) -> np.ndarray:
    """Points every ``step`` metres along the outline of ``shape`` standing at (x, y) turned by ``yaw``."""
    outline = np.asarray(shape.footprint, float)
    c, s = math.cos(yaw), math.sin(yaw)
    outline = outline @ np.array([[c, s], [-s, c]]) + (x, y)
    samples = []
    for a, b in zip(outline, np.roll(outline, -1, axis=0), strict=True):
        k = max(1, int(math.ceil(np.linalg.norm(b - a) / step)))
        samples.append(a + (b - a) * (np.arange(k) / k)[:, None])
    return np.concatenate(samples)


def packing(case: Case, near: float = 0.01, around: float = 0.02, step: float = 5e-4) -> Packing:
    """The target's ``Packing`` in ``case`` as laid out (upright footprints), its outline sampled
    every ``step`` metres."""
    t = case.target
    points = _outline_points(t.geometry, t.position[0], t.position[1], t.euler[2], step)
    others = [o for i, o in enumerate(case.objects) if i != case.target_index]
    parts = [q for o in others for q in parts_at(o.geometry, o.position[0], o.position[1], o.euler[2])]
    enclosed = float((_point_distances(points, parts) <= near).mean()) if parts else 0.0
    gaps = [footprint_distance(t, o) for o in others]
    return Packing(enclosed, sum(g <= around for g in gaps), min(gaps, default=math.inf))
