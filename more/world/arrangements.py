"""Seeded generators of new cases: upright blocks whose footprints keep an exact polygon clearance
from each other (geometry only; ``more.world.suites`` adds the physics check that makes a case
adversarial)."""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Literal, NamedTuple

import numpy as np

from more.world.blocks import BLOCK_HEIGHT, GENERATED_SHAPES, PALETTE, SHAPES
from more.world.cases import Case, CaseObject
from more.world.footprints import RADIUS, distance, parts_at, soup
from more.world.workspace import WORKSPACE


def rest_z(height: float) -> float:
    """Centre height of an upright prism ``height`` tall set on the table, metres: half its height plus
    1 mm, as in the paper cases (the simulator settles it from there)."""
    return height / 2 + 0.001


REST_Z = rest_z(BLOCK_HEIGHT)
"""Centre height of a generated upright block, metres."""
MARGIN = 0.03
"""Default distance, metres, that generated footprints keep from the workspace edge."""

Rng = np.random.Generator
_SHAPE_NAMES = GENERATED_SHAPES


class _Placed(NamedTuple):  # a generated block: centre (m), yaw (rad), world footprint parts
    shape: str
    x: float
    y: float
    yaw: float
    parts: list[np.ndarray]

    @property
    def radius(self) -> float:
        return RADIUS[self.shape]


class _Crowded(Exception):
    """A layout attempt found no room for an object; the generator starts a fresh layout."""


_NEAR = 0.01  # bounding-circle gap (m) below which the exact polygon distance is computed
_ATTEMPTS = 200  # placements tried per object before a layout is abandoned
_CONTACT_TOL = 1e-4  # a sliding object stops within this distance (m) above its gap
_RING = 3  # adversarial: objects that must touch the target (at their gap)
EDGE = (0.04, 0.08)
"""(near, far): metres from the table's side to an edge target's centre: a 10 cm push towards that
side carries the target off the table."""
EDGE_MARGIN = 0.01
"""Footprint clearance from the table's edge in edge cases (metres): blocks may stand near it."""
KINDS = ("adversarial", "simple", "easy")
"""The generated suites' kinds (``generate_suite``)."""


def _place(shape: str, x: float, y: float, yaw: float) -> _Placed:
    return _Placed(shape, float(x), float(y), float(yaw), parts_at(shape, x, y, yaw))


def _clearance(cand: _Placed, placed: Sequence[_Placed]) -> float:
    """Lower bound of the footprint distance from ``cand`` to all of ``placed`` (m), exact when that
    distance is under ``_NEAR``; bounding circles stand in for far objects. Any placed objects with
    ``x``, ``y``, ``parts`` and a bounding ``radius`` will do (``more.world.novel``'s too)."""
    bounds = [math.hypot(cand.x - p.x, cand.y - p.y) - cand.radius - p.radius for p in placed]
    near = [p for p, lb in zip(placed, bounds, strict=True) if lb < _NEAR]
    far = min((lb for lb in bounds if lb >= _NEAR), default=math.inf)
    if not near:
        return far
    t = soup([q for p in near for q in p.parts], [(p.x, p.y) for p in near])
    return min(far, distance(soup(cand.parts, [(cand.x, cand.y)]), t))


def _inside(p: _Placed, margin: float) -> bool:
    (x0, x1), (y0, y1), _ = WORKSPACE.bounds
    pts = np.concatenate(p.parts)
    (lx, ly), (hx, hy) = pts.min(axis=0), pts.max(axis=0)
    return bool(lx >= x0 + margin and ly >= y0 + margin and hx <= x1 - margin and hy <= y1 - margin)


def _in_disc(rng: Rng, centre: Sequence[float], radius: float) -> tuple[float, float]:
    rho, phi = radius * math.sqrt(rng.random()), 2 * math.pi * rng.random()
    return centre[0] + rho * math.cos(phi), centre[1] + rho * math.sin(phi)


def _yaw(rng: Rng) -> float:
    return float(rng.uniform(-math.pi, math.pi))


def _start(rng: Rng, n_objects: int, radius: float, margin: float,
           edge: tuple[float, float] | None = None) -> tuple[list[str], _Placed]:
    """Shapes of all objects and the placed target: within ``radius`` (m) of the workspace centre,
    or with ``edge`` = (near, far), its centre ``near``..``far`` metres from a random side of the
    table, along that side within its middle 60 %."""
    if n_objects < 1:
        raise ValueError(f"n_objects must be at least 1, got {n_objects}")
    shapes = [_SHAPE_NAMES[i] for i in rng.integers(len(_SHAPE_NAMES), size=n_objects)]
    target = _place(shapes[0], *target_xy(rng, radius, edge), _yaw(rng))
    if not _inside(target, margin):
        raise _Crowded
    return shapes, target


def target_xy(rng: Rng, radius: float, edge: tuple[float, float] | None = None) -> tuple[float, float]:
    """A target's centre: within ``radius`` (m) of the workspace centre, or with ``edge`` = (near, far),
    ``near``..``far`` metres from a random side of the table, along that side within its middle 60 %."""
    if edge is None:
        return _in_disc(rng, WORKSPACE.center, radius)
    (x0, x1), (y0, y1) = WORKSPACE.bounds[0], WORKSPACE.bounds[1]
    inset, along = float(rng.uniform(*edge)), float(rng.uniform(0.2, 0.8))
    side = int(rng.integers(4))
    return [(x0 + inset, y0 + along * (y1 - y0)), (x1 - inset, y0 + along * (y1 - y0)),
            (x0 + along * (x1 - x0), y0 + inset), (x0 + along * (x1 - x0), y1 - inset)][side]


def _to_case(placed: list[_Placed], rng: Rng, name: str) -> Case:
    others = rng.permutation(np.arange(1, len(PALETTE)))
    colours = [0] + [int(others[i % len(others)]) for i in range(len(placed) - 1)]
    rgbs = [tuple(c / 255 for c in PALETTE[k]) for k in colours]
    return Case(tuple(CaseObject(p.shape, rgb, (p.x, p.y, REST_Z), (0, 0, p.yaw))
                      for p, rgb in zip(placed, rgbs, strict=True)), name=name)


def _retry(build: Callable[[], Case], accept: Callable[[Case], bool] | None, max_tries: int) -> Case:
    for _ in range(max_tries):
        try:
            case = build()
        except _Crowded:
            continue
        if accept is None or accept(case):
            return case
    raise RuntimeError(f"no acceptable layout in {max_tries} tries")


def generate_cluttered(rng: Rng, n_objects: int, gap: float = 0.005, density: float = 0.25,
                       target_radius: float = 0.08, margin: float = MARGIN,
                       accept: Callable[[Case], bool] | None = None, max_tries: int = 100,
                       name: str = "cluttered") -> Case:
    """Loose clutter: the target within ``target_radius`` (m) of the workspace centre, the others at
    random in a disc around it whose area is the objects' footprint area / ``density`` (0-1).

    Every footprint pair keeps ``gap`` metres; footprints keep ``margin`` metres from the workspace edge.
    Blocks stand upright at ``REST_Z`` with random yaw. A layout is redrawn (same ``rng``) when it fails
    or ``accept`` rejects it; ``RuntimeError`` after ``max_tries``.
    """
    def build() -> Case:
        shapes, target = _start(rng, n_objects, target_radius, margin)
        radius = math.sqrt(sum(SHAPES[s].footprint_area for s in shapes) / (math.pi * density))
        placed = [target]
        for shape in shapes[1:]:
            for attempt in range(1, _ATTEMPTS + 1):
                cand = _place(shape, *_in_disc(rng, (target.x, target.y), radius), _yaw(rng))
                if _inside(cand, margin) and _clearance(cand, placed) >= gap:
                    placed.append(cand)
                    break
                if attempt % 50 == 0:
                    radius *= 1.15  # denser than the shapes allow: widen the disc
            else:
                raise _Crowded
        return _to_case(placed, rng, name)

    return _retry(build, accept, max_tries)


def _slide_in(placed: list[_Placed], shape: str, angle: float, yaw: float, gap: float) -> _Placed | None:
    """Move ``shape`` along the ray from the target at ``angle`` (rad, world frame) from beyond every
    placed object inwards until its clearance is ``gap`` (conservative advancement: a step never exceeds
    the clearance in excess of ``gap``, so nothing is ever crossed). None if it does not settle."""
    t = placed[0]
    ux, uy = math.cos(angle), math.sin(angle)
    s = max(math.hypot(p.x - t.x, p.y - t.y) + RADIUS[p.shape] for p in placed) + RADIUS[shape] + gap + 1e-3
    for _ in range(100):
        cand = _place(shape, t.x + s * ux, t.y + s * uy, yaw)
        excess = _clearance(cand, placed) - gap
        if excess < _CONTACT_TOL:
            return cand
        s -= excess
    return None


def generate_adversarial(rng: Rng, n_objects: int,
                         gap_range: tuple[float, float] = (0.001, 0.004), target_radius: float = 0.04,
                         margin: float = MARGIN, accept: Callable[[Case], bool] | None = None,
                         max_tries: int = 100, name: str = "adversarial",
                         edge: tuple[float, float] | None = None) -> Case:
    """Tight clutter around the target, which stands within ``target_radius`` (m) of the centre, or,
    with ``edge`` = (near, far) metres, that far from a side of the table (``EDGE``: within one push
    of the edge, so a push the wrong way sends it off; the paper's own cases have such targets).

    Each other object gets a gap drawn from ``gap_range`` (m) and slides in along a ray from the target
    until it is that gap from the objects already placed (first tries spread the rays over equal angular
    sectors in random order). The first three stop against the target itself, so it ends up surrounded
    by at least ``min(n_objects - 1, 3)`` objects at their gap. Footprints keep ``margin`` metres from
    the workspace edge. Upright at ``REST_Z``, random yaw; ``accept`` and ``max_tries`` as in
    ``generate_cluttered``.
    """
    def build() -> Case:
        shapes, target = _start(rng, n_objects, target_radius, margin, edge)
        placed = [target]
        sectors = rng.permutation(max(n_objects - 1, 1))
        for i, shape in enumerate(shapes[1:]):
            gap = float(rng.uniform(*gap_range))
            for attempt in range(_ATTEMPTS):
                turn = (sectors[i] + rng.random()) / len(sectors) if attempt < 5 else rng.random()
                cand = _slide_in(placed, shape, 2 * math.pi * turn, _yaw(rng), gap)
                # the first _RING objects must stop against the target itself, so it is surrounded
                if (cand is not None and _inside(cand, margin)
                        and (i >= _RING or _clearance(cand, [target]) < gap + _CONTACT_TOL)):
                    placed.append(cand)
                    break
            else:
                raise _Crowded
        return _to_case(placed, rng, name)

    return _retry(build, accept, max_tries)


def generate_suite(seed: int, n_cases: int, kind: Literal["adversarial", "simple", "easy"] = "adversarial",
                   accept: Callable[[Case], bool] | None = None, max_tries: int = 100) -> list[Case]:
    """``n_cases`` generated cases named ``adv-000``... (5-11 objects, ``generate_adversarial``; the
    odd ones with the target by the table's edge),
    ``simple-000``... (the same tight packing with 4-6 objects) or ``easy-000``... (3-6 objects,
    ``generate_cluttered``). Case i depends only on (seed, i): ``generate_case``."""
    if kind not in KINDS:
        raise ValueError(f"kind must be 'adversarial', 'simple' or 'easy', got {kind!r}")
    return [generate_case(seed, i, kind, accept, max_tries) for i in range(n_cases)]


def generate_case(seed: int, index: int, kind: Literal["adversarial", "simple", "easy"] = "adversarial",
                  accept: Callable[[Case], bool] | None = None, max_tries: int = 100) -> Case:
    """Case ``index`` of ``generate_suite(seed, ..., kind)``, drawn from its own generator (seeded by
    (seed, index)), so the cases of a suite can be generated in any order or in parallel."""
    if kind not in KINDS:
        raise ValueError(f"kind must be 'adversarial', 'simple' or 'easy', got {kind!r}")
    rng = np.random.default_rng([seed, index])
    if kind == "adversarial":  # every odd case has its target by the table's edge (issue 28)
        n = int(rng.integers(5, 12))
        edge = {"edge": EDGE, "margin": EDGE_MARGIN} if index % 2 else {}
        return generate_adversarial(rng, n, accept=accept, max_tries=max_tries, name=f"adv-{index:03d}", **edge)
    if kind == "simple":  # with 3 blocks the target is rarely boxed in: the filter needs more tries
        n = int(rng.integers(4, 7))
        return generate_adversarial(rng, n, accept=accept, max_tries=4 * max_tries, name=f"simple-{index:03d}")
    n = int(rng.integers(3, 7))
    return generate_cluttered(rng, n, accept=accept, max_tries=max_tries, name=f"easy-{index:03d}")
