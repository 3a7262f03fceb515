"""Case files that declare shapes of their own (``shape NAME HEIGHT x y ... / ...``, more.world.cases):
they load into the real world at their geometry, round-trip exactly, and malformed declarations are
refused with a ``CaseError`` naming the file, line and what is wrong."""

from __future__ import annotations

import numpy as np
import pytest

from more.world.cases import CaseError, CaseObject, dumps, load, loads, save
from more.world.footprints import centroid, footprint, iou, parts_at
from more.world.world import World

L_BAR = "shape ell 0.05 -0.04 -0.03 0.04 -0.03 0.04 -0.01 -0.04 -0.01 / -0.04 -0.01 -0.02 -0.01 -0.02 0.03 -0.04 0.03"
PENTAGON = "shape pent 0.035 " + " ".join(f"{0.03 * np.cos(a):.5f} {0.03 * np.sin(a):.5f}"
                                          for a in 2 * np.pi * np.arange(5) / 5)
TEXT = f"""# an L bar (two parts), a pentagon and a library cube
{L_BAR}
{PENTAGON}
ell 0.3 0.5 0.7 0.5 0.0 0.025 0 0 0.3
pent 0.9 0.1 0.1 0.42 0.06 0.0175 0 0 0
cube.urdf 0.1 0.9 0.1 0.58 -0.06 0.0225 0 0 0
"""


def test_a_case_with_its_own_shapes_loads_round_trips_and_plays_at_its_geometry(tmp_path):
    case = loads(TEXT, "own.txt")
    ell, pent, cube = case.objects
    assert (ell.shape, pent.shape, cube.shape) == ("ell", "pent", "cube")
    assert cube.custom is None and ell.geometry.height == 0.05 and len(ell.geometry.parts) == 2
    assert ell.geometry.outline is not None and len(ell.geometry.outline) == 6  # the L's union: 6 corners
    save(case, tmp_path / "own.txt")
    again = load(tmp_path / "own.txt")
    assert again.objects == case.objects and dumps(again) == dumps(case)
    assert dumps(case).splitlines()[0].startswith("shape ell 0.05 ")

    with World() as world:
        world.load(case)
        obs = world.observe()
        tops = [float(obs.height[obs.seg == k + 1].max()) for k in range(3)]
        assert tops == pytest.approx([0.05, 0.035, 0.045], abs=2e-3)  # each prism at its own height
        area = [(obs.seg == k + 1).sum() * world.workspace.pix_size ** 2 for k in range(3)]
        assert area[0] == pytest.approx(0.08 * 0.02 + 0.02 * 0.04, rel=0.08)  # the whole L, both parts
        rest = world.positions()
        assert np.allclose(rest[:, 2], [0.025, 0.0175, 0.0225], atol=1.5e-3) and not world.blown_up()


def test_footprint_helpers_take_a_declared_shape():
    ell = loads(TEXT, "own.txt").objects[0]
    parts = footprint(ell)
    assert iou(parts, parts_at(ell.geometry, *ell.position[:2], ell.euler[2])) == pytest.approx(1.0)
    shifted = parts_at(ell.geometry, ell.position[0] + 0.01, ell.position[1], ell.euler[2])
    assert 0.3 < iou(parts, shifted) < 0.9
    # the L's centroid lies towards its long bar, off the origin the parts are given in
    assert np.linalg.norm(centroid(parts) - np.asarray(ell.position[:2])) > 0.005


@pytest.mark.parametrize(("line", "problem"), [
    ("shape sq 0.05 0 0 0.02 0 0.02", "odd count"),
    ("shape sq 0.05 0 0 0.02 0", "vertices"),
    ("shape sq 0.005 0 0 0.02 0 0.02 0.02", "height"),
    ("shape sq 0.05 0 0 0.02 0 0.02 x", "not a number"),
    ("shape sq 0.05 0 0 0.02 0 0.01 0.005 0.02 0.02 0 0.02", "not convex"),
    ("shape star 0.05 0.0300 0.0000 -0.0243 0.0176 0.0093 -0.0285 0.0093 0.0285 -0.0243 -0.0176", "cross"),
    ("shape sq 0.05 0 0 0.3 0 0.3 0.3", "from the shape's origin"),
    ("shape cube 0.05 0 0 0.02 0 0.02 0.02", "taken"),
    ("shape 9x 0.05 0 0 0.02 0 0.02 0.02", "a letter"),
])
def test_a_malformed_shape_line_is_refused_naming_the_line(line, problem):
    text = f"# a comment\n{line}\ncube.urdf 0.1 0.1 0.1 0.5 0 0.0225 0 0 0\n"
    with pytest.raises(CaseError, match=r"bad\.txt:2: ") as err:
        loads(text, "bad.txt")
    assert problem in str(err.value)


def test_an_object_of_an_undeclared_shape_names_the_fix():
    with pytest.raises(CaseError, match=r"bad\.txt:1: field 'shape'.*'wedge'.*shape NAME HEIGHT"):
        loads("wedge 0 0 1 0.5 0 0.02 0 0 0\n", "bad.txt")
    with pytest.raises(CaseError, match=r"bad\.txt:3: .*declared before"):
        loads(f"{PENTAGON}\n# again\n{PENTAGON}\n", "bad.txt")
    with pytest.raises(ValueError, match="no library shape"):
        CaseObject("wedge", (0, 0, 1), (0.5, 0, 0.02), (0, 0, 0))
