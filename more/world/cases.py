"""Case files in the paper's text format.

Format (docs/REFERENCE.md §3, docs/DESIGN.md §4): one object per line, 10 whitespace-separated fields
``shape.urdf r g b x y z roll pitch yaw``: colour in [0, 1], centre in metres (world frame), Euler angles
in radians (PyBullet fixed-axis X, Y, Z). The first object line is the target. Blank lines and lines whose
first non-blank character is ``#`` are skipped (no trailing comments); error line numbers count every
physical line from 1.

An object of a shape outside the library (``blocks.SHAPES``) is declared first on its own line,
``shape NAME HEIGHT x1 y1 x2 y2 ... [/ x1 y1 ...]``: a prism ``HEIGHT`` metres tall whose footprint is
the union of the convex polygons given (object frame, metres, ``/`` between parts, 3 to 32 vertices
each); object lines after it name it by ``NAME`` (no ``.urdf``). ``dumps`` writes the declarations of
a case's own shapes before its objects.
Generated cases come from ``more.world.arrangements`` and ``more.world.novel``.
"""

from __future__ import annotations

import itertools
import math
import os
import re
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from more.infra.atomic import write_text
from more.world.blocks import BLOCK_HEIGHT, SHAPES, BlockShape, custom_shape
from more.world.footprints import overlap, upright
from more.world.workspace import WORKSPACE

MAX_OVERLAP = 0.6
"""The largest share of a block's footprint that may start inside another block's. Measured on the
paper's cases: every pair without a half-cube overlaps at most 2.1 mm; 38 half-cube pairs of the
train cases overlap 3-23 mm, up to 50.5 % of the half-cube, because those files lay half-cubes out
for a 4.5 x 2.25 cm block and others for the 2.25 x 4.5 cm one of docs/REFERENCE.md §2 (the
simulator pushes them apart as it loads them). Blocks at one pose overlap 100 %."""
FIELDS = ("shape", "r", "g", "b", "x", "y", "z", "roll", "pitch", "yaw")
"""Field names of a case line, in order."""
Z_LIMITS = (-0.01, 0.4)
"""Accepted object-centre heights, metres (a block lying on its side or stacked is still well inside)."""
_FILE_NAMES = {f"{name}.urdf": name for name in SHAPES}
SHAPE_KEYWORD = "shape"
"""First field of a line declaring a case's own shape (module docstring)."""
HEIGHT_LIMITS = (0.01, 0.15)
"""Accepted heights of a declared shape, metres."""
SIZE_LIMIT = 0.15
"""A declared shape's vertices lie within this distance of its origin, metres."""
PART_VERTICES = (3, 32)
"""Vertices of each convex part of a declared shape, at least and at most."""
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_-]*$")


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
        custom: the object's own geometry when ``shape`` names none of ``blocks.SHAPES`` (a case
            file's ``shape`` line, a generated novel object); None for a library block.
    """

    shape: str
    rgb: tuple[float, float, float]
    position: tuple[float, float, float]
    euler: tuple[float, float, float]
    custom: BlockShape | None = None

    def __post_init__(self) -> None:
        for field in ("rgb", "position", "euler"):  # plain floats: numpy scalars would break dumps
            values = tuple(float(v) for v in getattr(self, field))
            if len(values) != 3:
                raise ValueError(f"CaseObject.{field} needs 3 values, got {len(values)}")
            object.__setattr__(self, field, values)
        if self.custom is None and self.shape not in SHAPES:
            raise ValueError(f"CaseObject shape {self.shape!r} is no library shape and has no custom geometry")
        if self.custom is not None and self.custom.name != self.shape:
            raise ValueError(f"CaseObject shape {self.shape!r} with custom geometry named {self.custom.name!r}")

    @property
    def geometry(self) -> BlockShape:
        """The object's shape: its ``custom`` one, else the library's ``shape``."""
        return self.custom if self.custom is not None else SHAPES[self.shape]

    @property
    def file_name(self) -> str:
        """Shape as written in case files: ``cube.urdf`` for a library block, the bare name of a
        declared one."""
        return self.shape if self.custom is not None else f"{self.shape}.urdf"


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


def _parse_line(tokens: list[str], where: str, declared: dict[str, BlockShape]) -> CaseObject:
    def error(i: int, problem: str) -> CaseError:
        return CaseError(f"{where}: field '{FIELDS[i]}' ({_ordinal(i + 1)}): {problem}")

    layout = f"a line holds {len(FIELDS)} fields: {' '.join(FIELDS)}"
    if len(tokens) < len(FIELDS):
        raise error(len(tokens), f"missing ({layout}; got {len(tokens)})")
    if len(tokens) > len(FIELDS):
        raise CaseError(f"{where}: field {len(FIELDS) + 1} ({_ordinal(len(FIELDS) + 1)}, after 'yaw'): "
                        f"unexpected extra value {tokens[len(FIELDS)]!r} ({layout}; got {len(tokens)})")
    custom = declared.get(tokens[0])
    shape = tokens[0] if custom is not None else _FILE_NAMES.get(tokens[0])
    if shape is None:
        own = f"; declared in this file: {', '.join(declared)}" if declared else ""
        raise error(0, f"unknown shape file {tokens[0]!r}; known: {', '.join(_FILE_NAMES)}{own} "
                       f"(a shape of your own: a '{SHAPE_KEYWORD} NAME HEIGHT x y ...' line before its objects)")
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
    return CaseObject(shape, (v[0], v[1], v[2]), (v[3], v[4], v[5]), (v[6], v[7], v[8]), custom)


def _parse_shape(tokens: list[str], where: str, declared: dict[str, BlockShape]) -> BlockShape:
    """A ``shape NAME HEIGHT x y ... [/ x y ...]`` line (module docstring) as a prism of convex parts."""
    layout = f"'{SHAPE_KEYWORD} NAME HEIGHT x1 y1 x2 y2 ... [/ x1 y1 ...]'"
    if len(tokens) < 3:
        raise CaseError(f"{where}: a shape line needs a name, a height and vertices ({layout})")
    name = tokens[1]
    if not _NAME.match(name) or name.endswith(".urdf"):
        raise CaseError(f"{where}: shape name {name!r}: a letter, then letters, digits, '_' or '-'")
    if name in SHAPES or name in declared:
        taken = "a library shape" if name in SHAPES else "declared before"
        raise CaseError(f"{where}: shape name {name!r} is taken ({taken})")
    try:
        height = float(tokens[2])
    except ValueError:
        raise CaseError(f"{where}: shape {name}: height {tokens[2]!r} is not a number") from None
    if not HEIGHT_LIMITS[0] <= height <= HEIGHT_LIMITS[1]:
        raise CaseError(f"{where}: shape {name}: height {tokens[2]!r} m outside {list(HEIGHT_LIMITS)}")
    parts, groups = [], [[]]
    for token in tokens[3:]:
        if token == "/":
            groups.append([])
        else:
            groups[-1].append(token)
    for k, group in enumerate(groups, start=1):
        label = f"{where}: shape {name}, part {k}"
        if len(group) % 2:
            raise CaseError(f"{label}: {len(group)} coordinates, an odd count (x y pairs)")
        if not PART_VERTICES[0] <= len(group) // 2 <= PART_VERTICES[1]:
            lo, hi = PART_VERTICES
            raise CaseError(f"{label}: {len(group) // 2} vertices (a part has {lo} to {hi})")
        try:
            q = [float(t) for t in group]
        except ValueError:
            raise CaseError(f"{label}: a coordinate is not a number ({' '.join(group)})") from None
        if not all(math.isfinite(v) for v in q):
            raise CaseError(f"{label}: a coordinate is not finite")
        pts = tuple(zip(q[0::2], q[1::2], strict=True))
        if max(math.hypot(x, y) for x, y in pts) > SIZE_LIMIT:
            raise CaseError(f"{label}: a vertex lies more than {SIZE_LIMIT} m from the shape's origin")
        problem = convex_problem(pts)
        if problem:
            raise CaseError(f"{label}: {problem}")
        parts.append(ccw(pts))
    return custom_shape(name, parts, height)


def ccw(part: Sequence[tuple[float, float]]) -> tuple[tuple[float, float], ...]:
    """A polygon's vertices counter-clockwise (as given when they are)."""
    x = [v[0] for v in part]
    y = [v[1] for v in part]
    twice = sum(x[i] * y[i - len(x) + 1] - y[i] * x[i - len(x) + 1] for i in range(len(x)))
    return tuple(part) if twice > 0 else tuple(reversed(part))


def convex_problem(part: Sequence[tuple[float, float]]) -> str:
    """Why ``part`` is no convex polygon of positive area (``""`` when it is one): all turns of one
    sign, none reversing, no repeated vertex."""
    n = len(part)
    turns = []
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = part[i - 1], part[i], part[(i + 1) % n]
        turns.append((bx - ax) * (cy - by) - (by - ay) * (cx - bx))
    if any(abs(t) < 1e-12 for t in turns):
        return "two edges in a line or a repeated vertex"
    if not (all(t > 0 for t in turns) or all(t < 0 for t in turns)):
        return "not convex (split it into convex parts with '/')"
    turning = 0.0  # a star polygon turns one way at every vertex too, but twice round
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = part[i - 1], part[i], part[(i + 1) % n]
        turning += math.atan2(turns[i], (bx - ax) * (cx - bx) + (by - ay) * (cy - by))
    if abs(abs(turning) - 2 * math.pi) > 1e-6:
        return "edges cross each other"
    x = [v[0] for v in part]
    y = [v[1] for v in part]
    area = 0.5 * abs(sum(x[i] * y[(i + 1) % n] - y[i] * x[(i + 1) % n] for i in range(n)))
    if area < 1e-6:
        return f"area {area * 1e4:.3f} cm^2, below 0.01 cm^2"
    return ""


def check_overlaps(objects: Sequence[CaseObject], source: str = "<case>",
                   lines: Sequence[int] | None = None) -> None:
    """``CaseError`` naming ``source`` and both objects (their ``lines``) when two blocks standing on
    the table interpenetrate by more than ``MAX_OVERLAP`` of the smaller footprint: no simulator
    can play such a start, it only blows the blocks apart. Blocks on their sides or stacked are not
    compared (their footprints are not their outlines)."""
    lines = list(lines) if lines is not None else list(range(1, len(objects) + 1))
    for i, j in itertools.combinations(range(len(objects)), 2):
        a, b = objects[i], objects[j]
        if not (upright(a) and upright(b)) or abs(a.position[2] - b.position[2]) > BLOCK_HEIGHT / 2:
            continue
        o = overlap(a, b, resolution=5e-4)
        if o.share > MAX_OVERLAP:
            raise CaseError(f"{source}: objects on lines {lines[i]} ({a.shape}) and {lines[j]} ({b.shape}) "
                            f"interpenetrate: {o.share:.0%} of the smaller footprint, {1000 * o.depth:.1f} mm deep "
                            f"(at most {MAX_OVERLAP:.0%} is accepted)")


def loads(text: str, source: str = "<string>", name: str | None = None) -> Case:
    """Parse case text; ``source`` names it in errors, ``name`` defaults to the stem of ``source``.
    Interpenetrating blocks are refused (``check_overlaps``)."""
    objects, lines, declared = [], [], {}
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if tokens and tokens[0] == SHAPE_KEYWORD:
            shape = _parse_shape(tokens, f"{source}:{lineno}", declared)
            declared[shape.name] = shape
        elif tokens and not tokens[0].startswith("#"):
            objects.append(_parse_line(tokens, f"{source}:{lineno}", declared))
            lines.append(lineno)
    if not objects:
        raise CaseError(f"{source}: no object lines (the file is empty or holds only blanks and comments)")
    check_overlaps(objects, source, lines)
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
    own = {o.shape: o.custom for o in case.objects if o.custom is not None}
    for o in case.objects:
        if o.custom is not None and own[o.shape] != o.custom:
            raise ValueError(f"case {case.name}: two different shapes named {o.shape!r}")
    header = "".join(_shape_line(shape) for shape in own.values())
    return header + "".join(" ".join([o.file_name, *map(repr, (*o.rgb, *o.position, *o.euler))]) + "\n"
                            for o in case.objects)


def _shape_line(shape: BlockShape) -> str:
    parts = " / ".join(" ".join(repr(v) for xy in part for v in xy) for part in shape.parts)
    return f"{SHAPE_KEYWORD} {shape.name} {shape.height!r} {parts}\n"


def save(case: Case, path: str | os.PathLike[str]) -> None:
    """Write ``case`` to ``path`` atomically (``more.infra.atomic``)."""
    write_text(path, dumps(case))
