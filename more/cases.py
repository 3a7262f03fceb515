"""Case files in the paper's text format, and seeded generators of new cases.

Format (reference-facts §3, DESIGN §4): one object per line, 10 whitespace-separated fields
``shape.urdf r g b x y z roll pitch yaw``: colour in [0, 1], centre in metres (world frame), Euler angles
in radians (PyBullet fixed-axis X, Y, Z). The first object line is the target. Blank lines and lines whose
first non-blank character is ``#`` are skipped (no trailing comments); error line numbers count every
physical line from 1. The generators are geometry only: upright blocks whose footprints (``blocks.SHAPES``
parts turned by yaw) keep an exact polygon clearance from each other.
"""

from __future__ import annotations

import math
import os
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np

from more.sim.blocks import BLOCK_HEIGHT, GENERATED_SHAPES, PALETTE, SHAPES
from more.sim.workspace import WORKSPACE

FIELDS = ("shape", "r", "g", "b", "x", "y", "z", "roll", "pitch", "yaw")
"""Field names of a case line, in order."""
Z_LIMITS = (-0.01, 0.4)
"""Accepted object-centre heights, metres (a block lying on its side or stacked is still well inside)."""
REST_Z = BLOCK_HEIGHT / 2 + 0.001
"""Centre height of a generated upright block, metres: half height plus 1 mm, as in the paper cases."""
MARGIN = 0.03
"""Default distance, metres, that generated footprints keep from the workspace edge."""

Rng = np.random.Generator
_FILE_NAMES = {f"{name}.urdf": name for name in SHAPES}
_SHAPE_NAMES = GENERATED_SHAPES


class CaseError(ValueError):
    """A case file (or text) that cannot be loaded; the message names the file, line and field."""


@dataclass(frozen=True)
class CaseObject:
    """One block of a case.

    Attributes:
        shape: shape name without ``.urdf`` (a key of ``blocks.SHAPES``: ``cube``, ``half-cube``, ...).
        rgb: colour, each channel in [0, 1].
        position: centre (x, y, z), metres, world frame.
        euler: (roll, pitch, yaw), radians, PyBullet fixed-axis XYZ convention.
    """

    shape: str
    rgb: tuple[float, float, float]
    position: tuple[float, float, float]
    euler: tuple[float, float, float]

    def __post_init__(self) -> None:
        for field in ("rgb", "position", "euler"):  # plain floats: numpy scalars would break dumps
            values = tuple(float(v) for v in getattr(self, field))
            if len(values) != 3:
                raise ValueError(f"CaseObject.{field} needs 3 values, got {len(values)}")
            object.__setattr__(self, field, values)

    @property
    def file_name(self) -> str:
        """Shape file name as written in case files, e.g. ``cube.urdf``."""
        return f"{self.shape}.urdf"


@dataclass(frozen=True)
class Case:
    """A scene: its objects in file order and which of them is the target.

    Attributes:
        objects: the blocks, in file (and loading) order.
        name: file stem (``testo01``) or generator name (``adv-000``).
        target_index: index of the target in ``objects``; 0 for every loaded or generated case.
    """

    objects: tuple[CaseObject, ...]
    name: str = "case"
    target_index: int = 0

    def __post_init__(self) -> None:
        object.__setattr__(self, "objects", tuple(self.objects))
        if not 0 <= self.target_index < len(self.objects):
            raise ValueError(f"target_index {self.target_index} outside 0..{len(self.objects) - 1}")

    @property
    def target(self) -> CaseObject:
        """The object to retrieve."""
        return self.objects[self.target_index]

    def switch_target(self, k: int) -> Case:
        """The reference's ``--switch k`` augmentation: object ``k`` becomes the target.

        The colours of the current target and object ``k`` are swapped (so the new target is blue), then
        object ``k`` is moved to the front: the result has ``target_index`` 0 and can be saved as a file.
        The other objects keep their relative order. The name gets a ``-s{k}`` suffix (also for k = 0).
        """
        if not 0 <= k < len(self.objects):
            raise IndexError(f"switch_target({k}): case {self.name} has {len(self.objects)} objects")
        objs, t = list(self.objects), self.target_index
        objs[t], objs[k] = replace(objs[t], rgb=objs[k].rgb), replace(objs[k], rgb=objs[t].rgb)
        objs.insert(0, objs.pop(k))
        return Case(tuple(objs), name=f"{self.name}-s{k}", target_index=0)


def _ordinal(n: int) -> str:
    suffix = {1: "st", 2: "nd", 3: "rd"}.get(n % 10 if n > 20 else n, "th")
    return f"{n}{suffix}"


def _parse_line(tokens: list[str], where: str) -> CaseObject:
    def error(i: int, problem: str) -> CaseError:
        return CaseError(f"{where}: field '{FIELDS[i]}' ({_ordinal(i + 1)}): {problem}")

    layout = f"a line holds {len(FIELDS)} fields: {' '.join(FIELDS)}"
    if len(tokens) < len(FIELDS):
        raise error(len(tokens), f"missing ({layout}; got {len(tokens)})")
    if len(tokens) > len(FIELDS):
        raise CaseError(f"{where}: field {len(FIELDS) + 1} ({_ordinal(len(FIELDS) + 1)}, after 'yaw'): "
                        f"unexpected extra value {tokens[len(FIELDS)]!r} ({layout}; got {len(tokens)})")
    shape = _FILE_NAMES.get(tokens[0])
    if shape is None:
        raise error(0, f"unknown shape file {tokens[0]!r}; known: {', '.join(_FILE_NAMES)}")
    v: list[float] = []
    for i, token in enumerate(tokens[1:], start=1):
        try:
            v.append(float(token))
        except ValueError:
            raise error(i, f"could not parse {token!r} as a number") from None
        if not math.isfinite(v[-1]):
            raise error(i, f"{token!r} is not a finite number")
    for i in (1, 2, 3):
        if not 0.0 <= v[i - 1] <= 1.0:
            raise error(i, f"colour {v[i - 1]!r} outside [0, 1]")
    if not WORKSPACE.contains_xy((v[3], v[4])):
        (x0, x1), (y0, y1), _ = WORKSPACE.bounds
        i, lo, hi = (4, x0, x1) if not x0 <= v[3] <= x1 else (5, y0, y1)
        raise error(i, f"{v[i - 1]!r} m outside the workspace [{lo}, {hi}]")
    if not Z_LIMITS[0] <= v[5] <= Z_LIMITS[1]:
        raise error(6, f"{v[5]!r} m outside [{Z_LIMITS[0]}, {Z_LIMITS[1]}]")
    return CaseObject(shape, (v[0], v[1], v[2]), (v[3], v[4], v[5]), (v[6], v[7], v[8]))


def loads(text: str, source: str = "<string>", name: str | None = None) -> Case:
    """Parse case text; ``source`` names it in errors, ``name`` defaults to the stem of ``source``."""
    objects = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if tokens and not tokens[0].startswith("#"):
            objects.append(_parse_line(tokens, f"{source}:{lineno}"))
    if not objects:
        raise CaseError(f"{source}: no object lines (the file is empty or holds only blanks and comments)")
    return Case(tuple(objects), name=Path(source).stem if name is None else name)


def load(path: str | os.PathLike[str]) -> Case:
    """Load one case file; the case is named after the file stem. Raises ``CaseError`` on bad content."""
    path = Path(path)
    try:
        return loads(path.read_text(encoding="utf-8"), source=str(path), name=path.stem)
    except UnicodeDecodeError as e:
        raise CaseError(f"{path}: not UTF-8 text ({e})") from None


def load_dir(folder: str | os.PathLike[str]) -> list[Case]:
    """Load every ``*.txt`` in ``folder``, sorted by file name; ``CaseError`` if there is none."""
    files = sorted(Path(folder).glob("*.txt"), key=lambda p: p.name)
    if not files:
        raise CaseError(f"{folder}: no .txt case files (missing or empty folder)")
    return [load(p) for p in files]


def dumps(case: Case) -> str:
    """Case text, one line per object; ``repr`` floats so that ``loads(dumps(c))`` is exact."""
    if case.target_index != 0:
        raise ValueError(f"case {case.name}: files put the target first; use switch_target first")
    return "".join(" ".join([o.file_name, *map(repr, (*o.rgb, *o.position, *o.euler))]) + "\n"
                   for o in case.objects)


def save(case: Case, path: str | os.PathLike[str]) -> None:
    """Write ``case`` to ``path`` atomically (temporary file in the same folder, then ``os.replace``)."""
    path, text = Path(path), dumps(case)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.chmod(tmp, 0o644)  # mkstemp makes 0600 files; a case file is ordinary data
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


# ---- footprint geometry (world x/y, metres) ----

def _ccw(part: Sequence[Sequence[float]]) -> np.ndarray:
    q = np.asarray(part, dtype=float)
    twice_area = np.dot(q[:, 0], np.roll(q[:, 1], -1)) - np.dot(q[:, 1], np.roll(q[:, 0], -1))
    return q if twice_area > 0 else q[::-1].copy()


_LOCAL_PARTS = {name: [_ccw(p) for p in s.parts] for name, s in SHAPES.items()}
_RADIUS = {n: max(float(np.hypot(p[:, 0], p[:, 1]).max()) for p in ps) for n, ps in _LOCAL_PARTS.items()}


def _parts_at(shape: str, x: float, y: float, yaw: float) -> list[np.ndarray]:
    c, s = math.cos(yaw), math.sin(yaw)
    return [p @ np.array([[c, s], [-s, c]]) + (x, y) for p in _LOCAL_PARTS[shape]]


def footprint(obj: CaseObject) -> list[np.ndarray]:
    """Upright footprint: convex CCW parts ``[n_i, 2]``, world x, y in metres. Yaw only (roll and pitch
    are ignored, so for a tipped-over block this is not its outline)."""
    return _parts_at(obj.shape, obj.position[0], obj.position[1], obj.euler[2])


class _Soup(NamedTuple):
    """Edges ``a[j] -> b[j]`` of convex CCW parts, one part after the other from ``starts``, and one point
    inside each object (its centre: every block's bbox centre lies in its own footprint)."""

    a: np.ndarray
    b: np.ndarray
    starts: np.ndarray
    centres: np.ndarray


def _soup(parts: list[np.ndarray], centres: Sequence[Sequence[float]]) -> _Soup:
    starts = np.cumsum([0] + [len(p) for p in parts[:-1]])
    b = np.concatenate([np.roll(p, -1, axis=0) for p in parts])
    return _Soup(np.concatenate(parts), b, starts, np.asarray(centres, dtype=float).reshape(-1, 2))


def _point_edge_distance(p: np.ndarray, s: _Soup) -> float:
    d = s.b - s.a
    t = np.clip(np.einsum("pmk,mk->pm", p[:, None] - s.a, d) / np.einsum("mk,mk->m", d, d), 0.0, 1.0)
    gap = p[:, None] - s.a - t[..., None] * d
    return float(np.sqrt(np.einsum("pmk,pmk->pm", gap, gap).min()))


def _contains_any(s: _Soup, p: np.ndarray) -> bool:
    d, r = s.b - s.a, p[:, None] - s.a
    right_of_edge = d[:, 0] * r[..., 1] - d[:, 1] * r[..., 0] < 0
    return bool((~np.logical_or.reduceat(right_of_edge, s.starts, axis=1)).any())


def _edges_cross(s: _Soup, t: _Soup) -> bool:
    def side(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
        return (b - a)[..., 0] * (c - a)[..., 1] - (b - a)[..., 1] * (c - a)[..., 0]

    a, b, c, d = s.a[:, None], s.b[:, None], t.a[None], t.b[None]
    return bool(((side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)).any())


def _distance(s: _Soup, t: _Soup) -> float:
    # Disjoint unions of convex parts are closest at a vertex of one and an edge of the other; edges inside
    # a union (between parts of the concave block) are never nearer than its outline, so they do no harm.
    if _edges_cross(s, t) or _contains_any(s, t.centres) or _contains_any(t, s.centres):
        return 0.0
    return min(_point_edge_distance(s.a, t), _point_edge_distance(t.a, s))


def footprint_distance(a: CaseObject, b: CaseObject) -> float:
    """Distance between the upright footprints of two objects, metres; 0 when they touch or overlap."""
    return _distance(_soup(footprint(a), [a.position[:2]]), _soup(footprint(b), [b.position[:2]]))


# ---- generators ----

class _Placed(NamedTuple):  # a generated block: centre (m), yaw (rad), world footprint parts
    shape: str
    x: float
    y: float
    yaw: float
    parts: list[np.ndarray]


class _Crowded(Exception):
    """A layout attempt found no room for an object; the generator starts a fresh layout."""


_NEAR = 0.01  # bounding-circle gap (m) below which the exact polygon distance is computed
_ATTEMPTS = 200  # placements tried per object before a layout is abandoned
_CONTACT_TOL = 1e-4  # a sliding object stops within this distance (m) above its gap
_RING = 3  # adversarial: objects that must touch the target (at their gap)


def _place(shape: str, x: float, y: float, yaw: float) -> _Placed:
    return _Placed(shape, float(x), float(y), float(yaw), _parts_at(shape, x, y, yaw))


def _clearance(cand: _Placed, placed: list[_Placed]) -> float:
    """Lower bound of the footprint distance from ``cand`` to all of ``placed`` (m), exact when that
    distance is under ``_NEAR``; bounding circles stand in for far objects."""
    bounds = [math.hypot(cand.x - p.x, cand.y - p.y) - _RADIUS[cand.shape] - _RADIUS[p.shape] for p in placed]
    near = [p for p, lb in zip(placed, bounds, strict=True) if lb < _NEAR]
    far = min((lb for lb in bounds if lb >= _NEAR), default=math.inf)
    if not near:
        return far
    t = _soup([q for p in near for q in p.parts], [(p.x, p.y) for p in near])
    return min(far, _distance(_soup(cand.parts, [(cand.x, cand.y)]), t))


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


def _start(rng: Rng, n_objects: int, radius: float, margin: float) -> tuple[list[str], _Placed]:
    """Shapes of all objects and the placed target, within ``radius`` (m) of the workspace centre."""
    if n_objects < 1:
        raise ValueError(f"n_objects must be at least 1, got {n_objects}")
    shapes = [_SHAPE_NAMES[i] for i in rng.integers(len(_SHAPE_NAMES), size=n_objects)]
    target = _place(shapes[0], *_in_disc(rng, WORKSPACE.center, radius), _yaw(rng))
    if not _inside(target, margin):
        raise _Crowded
    return shapes, target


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
    s = max(math.hypot(p.x - t.x, p.y - t.y) + _RADIUS[p.shape] for p in placed) + _RADIUS[shape] + gap + 1e-3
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
                         max_tries: int = 100, name: str = "adversarial") -> Case:
    """Tight clutter around the target, which stands within ``target_radius`` (m) of the centre.

    Each other object gets a gap drawn from ``gap_range`` (m) and slides in along a ray from the target
    until it is that gap from the objects already placed (first tries spread the rays over equal angular
    sectors in random order). The first three stop against the target itself, so it ends up surrounded
    by at least ``min(n_objects - 1, 3)`` objects at their gap. Footprints keep ``margin`` metres from
    the workspace edge. Upright at ``REST_Z``, random yaw; ``accept`` and ``max_tries`` as in
    ``generate_cluttered``.
    """
    def build() -> Case:
        shapes, target = _start(rng, n_objects, target_radius, margin)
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
    """``n_cases`` generated cases named ``adv-000``... (5-11 objects, ``generate_adversarial``),
    ``simple-000``... (the same tight packing with 4-6 objects) or ``easy-000``... (3-6 objects,
    ``generate_cluttered``). Case i depends only on (seed, i)."""
    if kind not in ("adversarial", "simple", "easy"):
        raise ValueError(f"kind must be 'adversarial', 'simple' or 'easy', got {kind!r}")
    out = []
    for i in range(n_cases):
        rng = np.random.default_rng([seed, i])
        if kind == "adversarial":
            n = int(rng.integers(5, 12))
            out.append(generate_adversarial(rng, n, accept=accept, max_tries=max_tries, name=f"adv-{i:03d}"))
        elif kind == "simple":  # with 3 blocks the target is rarely boxed in: the filter needs more tries
            n = int(rng.integers(4, 7))
            out.append(generate_adversarial(rng, n, accept=accept, max_tries=4 * max_tries, name=f"simple-{i:03d}"))
        else:
            n = int(rng.integers(3, 7))
            out.append(generate_cluttered(rng, n, accept=accept, max_tries=max_tries, name=f"easy-{i:03d}"))
    return out
