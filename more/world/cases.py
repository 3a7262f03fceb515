"""Case files in the paper's text format.

Format (docs/REFERENCE.md §3, docs/DESIGN.md §4): one object per line, 10 whitespace-separated fields
``shape.urdf r g b x y z roll pitch yaw``: colour in [0, 1], centre in metres (world frame), Euler angles
in radians (PyBullet fixed-axis X, Y, Z). The first object line is the target. Blank lines and lines whose
first non-blank character is ``#`` are skipped (no trailing comments); error line numbers count every
physical line from 1.
Generated cases come from ``more.world.arrangements``.
"""

from __future__ import annotations

import itertools
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

from more.infra.atomic import write_text
from more.world.blocks import BLOCK_HEIGHT, SHAPES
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
    objects, lines = [], []
    for lineno, line in enumerate(text.splitlines(), start=1):
        tokens = line.split()
        if tokens and not tokens[0].startswith("#"):
            objects.append(_parse_line(tokens, f"{source}:{lineno}"))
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
    return "".join(" ".join([o.file_name, *map(repr, (*o.rgb, *o.position, *o.euler))]) + "\n"
                   for o in case.objects)


def save(case: Case, path: str | os.PathLike[str]) -> None:
    """Write ``case`` to ``path`` atomically (``more.infra.atomic``)."""
    write_text(path, dumps(case))
