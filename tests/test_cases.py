"""Tests of more.cases: the paper's case format, its errors, and the seeded generators."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

import cv2
import numpy as np
import pytest

from more.world import arrangements, cases, footprints
from more.world.blocks import PALETTE, SHAPES
from more.world.cases import Case, CaseError, CaseObject
from more.world.workspace import WORKSPACE

PAPER = Path(__file__).resolve().parents[2] / "shared" / "paper-cases"
PAPER_FILES = sorted(PAPER.glob("*/*.txt")) if PAPER.is_dir() else []
BLUE = PALETTE[0]
GOOD = "cube.urdf 0.3 0.47 0.65 0.5 0.0 0.0235 0 0 0"


def _paper_params() -> list:
    return [pytest.param(p, id=f"{p.parent.name}/{p.name}") for p in PAPER_FILES]


def _skip_without_paper() -> None:
    if not PAPER_FILES:
        pytest.skip(f"{PAPER} absent")


def _is_blue(o: CaseObject) -> bool:
    return tuple(round(c * 255) for c in o.rgb) == BLUE


@pytest.mark.parametrize("path", _paper_params())
def test_paper_case_loads_with_blue_target(path: Path) -> None:
    case = cases.load(path)
    assert case.name == path.stem
    assert case.target is case.objects[0]
    assert len(case.objects) == len([x for x in path.read_text().splitlines() if x.strip()])
    blue = [i for i, o in enumerate(case.objects) if _is_blue(o)]
    if path.parent.name == "train" and path.name == "004.txt":
        assert blue == [1]  # the documented anomaly (docs/REFERENCE.md §3): blue is on line 2
    else:
        assert blue == [0]


@pytest.mark.parametrize("path", _paper_params())
def test_paper_case_round_trips_exactly(path: Path, tmp_path: Path) -> None:
    case = cases.load(path)
    out = tmp_path / path.name
    cases.save(case, out)
    assert cases.load(out) == case
    assert cases.loads(cases.dumps(case), name=case.name) == case
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temporary file left behind


def test_paper_values_parse_to_nearest_double() -> None:
    _skip_without_paper()
    case = cases.load(PAPER / "train" / "004.txt")
    assert case.objects[0].shape == "cube"
    assert case.objects[0].position == (0.5, 0.0, 0.024)
    assert case.objects[0].euler[2] == float("6.414410000000000389e-01")


def test_load_dir_sorted_by_name() -> None:
    _skip_without_paper()
    loaded = cases.load_dir(PAPER / "train")
    assert [c.name for c in loaded] == [f"{i:03d}" for i in range(1, 64)]


def test_load_dir_ignores_other_files_and_needs_one(tmp_path: Path) -> None:
    with pytest.raises(CaseError, match="no .txt"):
        cases.load_dir(tmp_path)
    for name in ("b.txt", "a.txt"):
        (tmp_path / name).write_text(GOOD + "\n")
    (tmp_path / "c.json").write_text("{}")
    assert [c.name for c in cases.load_dir(tmp_path)] == ["a", "b"]


# (bad line, field named in the message)
BAD_LINES = {
    "missing": ("cube.urdf 0.3 0.47 0.65 0.5 0.0 0.0235 0 0", "'yaw' (10th)"),
    "missing_most": ("cube.urdf 0.3", "'g' (3rd)"),
    "extra": (GOOD + " 7", "(11th, after 'yaw')"),
    "unknown_shape": ("sphere.urdf 0.3 0.47 0.65 0.5 0.0 0.0235 0 0 0", "'shape' (1st)"),
    "bare_shape_name": ("cube 0.3 0.47 0.65 0.5 0.0 0.0235 0 0 0", "'shape' (1st)"),
    "non_numeric": ("cube.urdf 0.3 0.47 0.65 0.5 abc 0.0235 0 0 0", "'y' (6th): could not parse 'abc'"),
    "nan": ("cube.urdf 0.3 0.47 0.65 0.5 0.0 nan 0 0 0", "'z' (7th)"),
    "inf": ("cube.urdf 0.3 0.47 0.65 0.5 0.0 0.0235 0 0 -inf", "'yaw' (10th)"),
    "rgb_high": ("cube.urdf 0.3 1.5 0.65 0.5 0.0 0.0235 0 0 0", "'g' (3rd)"),
    "rgb_negative": ("cube.urdf -0.1 0.47 0.65 0.5 0.0 0.0235 0 0 0", "'r' (2nd)"),
    "x_outside": ("cube.urdf 0.3 0.47 0.65 0.75 0.0 0.0235 0 0 0", "'x' (5th)"),
    "y_outside": ("cube.urdf 0.3 0.47 0.65 0.5 -0.3 0.0235 0 0 0", "'y' (6th)"),
    "z_high": ("cube.urdf 0.3 0.47 0.65 0.5 0.0 0.5 0 0 0", "'z' (7th)"),
    "z_low": ("cube.urdf 0.3 0.47 0.65 0.5 0.0 -0.02 0 0 0", "'z' (7th)"),
}


@pytest.mark.parametrize("kind", sorted(BAD_LINES))
def test_bad_line_names_file_line_and_field(kind: str, tmp_path: Path) -> None:
    line, field = BAD_LINES[kind]
    path = tmp_path / "bad_case.txt"
    # the bad object sits on physical line 4: comments and blank lines still count
    path.write_text(f"{GOOD}\n# a note\n\n{line}\n{GOOD}\n")
    with pytest.raises(CaseError) as err:
        cases.load(path)
    message = str(err.value)
    assert message.startswith(f"{path}:4: field ")
    assert field in message
    if kind == "unknown_shape":
        assert all(f"{name}.urdf" in message for name in SHAPES)


@pytest.mark.parametrize("text", ["", "\n\n", "# only a comment\n   \n"])
def test_file_without_objects_is_an_error(text: str, tmp_path: Path) -> None:
    path = tmp_path / "empty_case.txt"
    path.write_text(text)
    with pytest.raises(CaseError, match="empty_case.txt: no object lines"):
        cases.load(path)


def test_comments_and_blank_lines_are_skipped() -> None:
    case = cases.loads(f"# target first\n\n  {GOOD}  \n\t\n# end\n{GOOD.replace('0.5', '0.6', 1)}\n")
    assert [o.position[0] for o in case.objects] == [0.5, 0.6]


def test_nothing_half_loaded(tmp_path: Path) -> None:
    path = tmp_path / "half.txt"
    path.write_text(f"{GOOD}\n{GOOD}\ncube.urdf 0.3 0.47 0.65 0.5 0.0 0.0235 0 0 x\n")
    result = None
    with pytest.raises(CaseError, match="half.txt:3: field 'yaw'"):
        result = cases.load(path)
    assert result is None


def test_save_is_atomic_on_failure(tmp_path: Path) -> None:
    path = tmp_path / "keep.txt"
    path.write_text(GOOD + "\n")
    two = cases.loads(f"{GOOD}\n{GOOD.replace(' 0.5 0.0 ', ' 0.6 0.0 ')}\n")
    with pytest.raises(ValueError, match="target first"):
        cases.save(Case(two.objects, name="x", target_index=1), path)
    assert path.read_text() == GOOD + "\n"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.txt"]


def test_case_object_fields_are_plain_floats() -> None:
    o = CaseObject("cube", np.array([0.1, 0.2, 0.3]), (np.float64(0.5), 0, np.float32(0.0235)), (0, 0, 1))
    assert all(type(v) is float for v in (*o.rgb, *o.position, *o.euler))
    text = cases.dumps(Case((o,)))
    assert "np." not in text and text.startswith("cube.urdf 0.1 0.2 0.3 0.5 0.0 ")
    assert cases.loads(text).objects[0] == o


def _three() -> Case:
    rows = (("cube", 0.1, 0.4, 0.1), ("rect", 0.2, 0.5, 0.2), ("triangle", 0.3, 0.6, 0.3))
    return cases.loads("\n".join(f"{s}.urdf {r} 0.5 0.5 {x} 0.0 0.0235 0 0 {yaw}" for s, r, x, yaw in rows))


def test_switch_target_moves_object_k_first_with_target_colour() -> None:
    case = _three()
    switched = case.switch_target(2)
    assert switched.target_index == 0 and switched.name == f"{case.name}-s2"
    assert [o.shape for o in switched.objects] == ["triangle", "cube", "rect"]
    assert [o.rgb[0] for o in switched.objects] == [0.1, 0.3, 0.2]
    assert switched.target.position == case.objects[2].position
    assert switched.target.rgb == case.objects[0].rgb
    assert case.switch_target(0).objects == case.objects
    with pytest.raises(IndexError):
        case.switch_target(3)


def test_switch_target_on_paper_case_keeps_one_blue_target() -> None:
    _skip_without_paper()
    case = cases.load(PAPER / "train" / "001.txt")
    for k in range(1, 5):
        switched = case.switch_target(k)
        assert _is_blue(switched.target) and sum(map(_is_blue, switched.objects)) == 1
        assert sorted(o.position for o in switched.objects) == sorted(o.position for o in case.objects)


def _obj(shape: str, x: float, y: float, yaw: float = 0.0) -> CaseObject:
    return CaseObject(shape, (0.5, 0.5, 0.5), (0.5 + x, y, 0.0235), (0.0, 0.0, yaw))


@pytest.mark.parametrize(("a", "b", "expected"), [
    (_obj("cube", 0, 0), _obj("cube", 0.05, 0), 0.005),
    (_obj("cube", 0, 0, math.pi / 4), _obj("cube", 0.07, 0, math.pi / 4), 0.07 - 0.045 * math.sqrt(2)),
    (_obj("concave", 0, 0), _obj("cube", 0, -0.048), 0.003),  # flat side
    (_obj("concave", 0, 0), _obj("cube", 0, 0.047), 0.002 * math.sqrt(2)),  # across the notch: corner-corner
    (_obj("rect", 0, 0), _obj("cylinder", 0, 0), 0.0),  # contained, no edges cross
    (_obj("cube", 0, 0), _obj("cube", 0, 0, math.pi / 4), 0.0),  # star: edges cross, no vertex inside
    (_obj("triangle", 0, 0), _obj("half-cube", 0.03, 0.0), 0.0),
])
def test_footprint_distance(a: CaseObject, b: CaseObject, expected: float) -> None:
    assert footprints.footprint_distance(a, b) == pytest.approx(expected, abs=1e-12)
    assert footprints.footprint_distance(b, a) == pytest.approx(expected, abs=1e-12)


def _raster_overlap(case: Case, px: float = 0.00025) -> int:
    """Independent check: most objects covering one 0.25 mm cell when each footprint is filled."""
    counts = np.zeros((int(0.448 / px) + 1,) * 2, np.uint8)
    origin = np.array([b[0] for b in WORKSPACE.bounds[:2]])
    for o in case.objects:
        mask = np.zeros_like(counts)
        for part in footprints.footprint(o):
            cv2.fillPoly(mask, [np.round((part - origin) / px).astype(np.int32)], 1)
        counts += mask
    return int(counts.max())


def _check_generated(case: Case, gap: float, margin: float = 0.03) -> None:
    objs = case.objects
    assert case.target_index == 0 and _is_blue(objs[0])
    others = [tuple(round(c * 255) for c in o.rgb) for o in objs[1:]]
    assert BLUE not in others and len(set(others)) == min(len(others), len(PALETTE) - 1)
    assert cases.loads(cases.dumps(case), name=case.name) == case  # the loader's checks accept it
    (x0, x1), (y0, y1), _ = WORKSPACE.bounds
    for o in objs:
        assert o.position[2] == arrangements.REST_Z and o.euler[:2] == (0.0, 0.0)
        pts = np.concatenate(footprints.footprint(o))
        assert pts[:, 0].min() >= x0 + margin and pts[:, 0].max() <= x1 - margin
        assert pts[:, 1].min() >= y0 + margin and pts[:, 1].max() <= y1 - margin
    for a, b in itertools.combinations(objs, 2):
        assert footprints.footprint_distance(a, b) >= gap - 1e-9
    assert _raster_overlap(case) == 1


def test_easy_suite_is_valid_and_loose() -> None:
    suite = arrangements.generate_suite(3, 5, "easy")
    assert [c.name for c in suite] == [f"easy-{i:03d}" for i in range(5)]
    for case in suite:
        assert 3 <= len(case.objects) <= 6
        _check_generated(case, gap=0.005)
        assert math.dist(case.target.position[:2], WORKSPACE.center) <= 0.08


def test_adversarial_suite_is_valid_and_tight() -> None:
    suite = arrangements.generate_suite(3, 5, "adversarial")
    assert [c.name for c in suite] == [f"adv-{i:03d}" for i in range(5)]
    for case in suite:
        objs = case.objects
        assert 5 <= len(objs) <= 11
        edge = int(case.name[-3:]) % 2 == 1  # odd cases: the target by the table's edge
        _check_generated(case, gap=0.001, margin=arrangements.EDGE_MARGIN if edge else arrangements.MARGIN)
        # every object slid in until it met an earlier one at its drawn gap (1-4 mm, 0.1 mm tolerance)
        for i in range(1, len(objs)):
            nearest = min(footprints.footprint_distance(objs[i], objs[j]) for j in range(i))
            assert 0.001 - 1e-9 <= nearest <= 0.004 + 1e-4 + 1e-9
        touching = [o for o in objs[1:] if footprints.footprint_distance(objs[0], o) <= 0.004 + 1e-4]
        assert len(touching) >= 3  # the target is surrounded, not merely near one neighbour
        (x0, x1), (y0, y1), _ = WORKSPACE.bounds
        x, y = case.target.position[:2]
        to_edge = min(x - x0, x1 - x, y - y0, y1 - y)
        if edge:  # within one 10 cm push of a side
            assert arrangements.EDGE[0] - 1e-9 <= to_edge <= arrangements.EDGE[1] + 1e-9
        else:
            assert math.dist(case.target.position[:2], WORKSPACE.center) <= 0.04


def test_generators_are_seeded() -> None:
    for kind in ("easy", "adversarial"):
        first = [cases.dumps(c) for c in arrangements.generate_suite(11, 3, kind)]
        assert first == [cases.dumps(c) for c in arrangements.generate_suite(11, 3, kind)]
        assert first != [cases.dumps(c) for c in arrangements.generate_suite(12, 3, kind)]
        assert arrangements.generate_suite(11, 5, kind)[2] == arrangements.generate_suite(11, 3, kind)[2]
    a = arrangements.generate_adversarial(np.random.default_rng(4), 8)
    assert a == arrangements.generate_adversarial(np.random.default_rng(4), 8)
    assert a != arrangements.generate_adversarial(np.random.default_rng(5), 8)
    with pytest.raises(ValueError):
        arrangements.generate_suite(0, 1, "hard")  # type: ignore[arg-type]


def test_accept_filter_retries_then_gives_up() -> None:
    seen: list[Case] = []

    def third(case: Case) -> bool:
        seen.append(case)
        return len(seen) == 3

    got = arrangements.generate_adversarial(np.random.default_rng(0), 6, accept=third)
    assert len(seen) == 3 and got is seen[2] and seen[0] != seen[2]
    with pytest.raises(RuntimeError):
        arrangements.generate_cluttered(np.random.default_rng(0), 4, accept=lambda c: False, max_tries=3)


def test_a_ten_object_case_measures_only_near_blocks_exactly(monkeypatch) -> None:
    """What keeps generation cheap: a clearance query computes the exact polygon distance to the
    blocks whose bounding circles come within ``_NEAR`` of the candidate, and only to those (the
    far ones are bounded by their circles); a ten-object cluster always has far pairs (blocks on
    opposite sides of the target), so some exact work is saved."""
    real_clearance, real_soup = arrangements._clearance, arrangements.soup
    soups: list[list[tuple[float, float]]] = []
    queries: list[tuple[set, set]] = []  # (centres measured exactly, centres within _NEAR by their circles)

    def soup(parts, centres):
        soups.append([tuple(c) for c in centres])
        return real_soup(parts, centres)

    def clearance(cand, placed):
        near = {(p.x, p.y) for p in placed if math.hypot(cand.x - p.x, cand.y - p.y)
                - footprints.RADIUS[cand.shape] - footprints.RADIUS[p.shape] < arrangements._NEAR}
        soups.clear()
        value = real_clearance(cand, placed)
        exact = set(soups[0]) if soups else set()  # the placed blocks' soup comes first, then the candidate's
        assert (cand.x, cand.y) not in exact
        queries.append((exact, near))
        seen.append(len(placed))
        return value

    seen: list[int] = []
    monkeypatch.setattr(arrangements, "soup", soup)
    monkeypatch.setattr(arrangements, "_clearance", clearance)
    rng = np.random.default_rng(0)
    for _ in range(3):
        assert len(arrangements.generate_adversarial(rng, 10).objects) == 10
    assert queries and all(exact == near for exact, near in queries), "exactly the near blocks, every query"
    assert sum(len(exact) for exact, _ in queries) < sum(seen), "far blocks are never measured exactly"


BLUE_RGB = "0.3058823529411765 0.4745098039215686 0.6549019607843137"


def test_blocks_at_one_pose_are_refused_naming_the_file_and_both_objects(tmp_path: Path) -> None:
    path = tmp_path / "stacked.txt"
    line = f"cube.urdf {BLUE_RGB} 0.5 0.0 0.0235 0 0 0\n"
    path.write_text("# three cubes at one pose\n" + line + line.replace("0.5 0.0", "0.51 0.0") + line)
    with pytest.raises(CaseError, match=r"stacked.txt: objects on lines 2 \(cube\) and 3 \(cube\) interpenetrate: "
                                        r"78% of the smaller footprint"):
        cases.load(path)


@pytest.mark.parametrize("gap_mm, refused", [(2.0, False), (-3.0, False), (-20.0, False), (-30.0, True)])
def test_overlap_tolerance_between_two_cubes(gap_mm: float, refused: bool) -> None:
    """Cubes (4.5 cm) side by side: a gap or a few mm inside each other load, 30 mm (67 %) does not."""
    x = 0.5 + 0.045 + gap_mm / 1000
    text = f"cube.urdf {BLUE_RGB} 0.5 0.0 0.0235 0 0 0\ncube.urdf {BLUE_RGB} {x} 0.0 0.0235 0 0 0\n"
    if refused:
        with pytest.raises(CaseError, match="lines 1 .cube. and 2 .cube. interpenetrate"):
            cases.loads(text, source="two.txt")
    else:
        assert len(cases.loads(text, source="two.txt").objects) == 2


def test_stacked_and_tipped_blocks_are_not_compared() -> None:
    """A block lying on another (testo09's cylinder on the target) or on its side is not an overlap."""
    text = (f"cube.urdf {BLUE_RGB} 0.5 0.0 0.0235 0 0 0\n"
            f"cube.urdf {BLUE_RGB} 0.5 0.0 0.0685 0 0 0\n"
            f"cylinder.urdf {BLUE_RGB} 0.5 0.0 0.0235 1.5708 0 0\n")
    assert len(cases.loads(text).objects) == 3


def test_an_upside_down_block_has_the_mirrored_footprint() -> None:
    """Roll pi turns the concave block over: its notch, on local +y upright, opens towards world -y."""
    upright = CaseObject("concave", (0, 0, 1), (0.5, 0.0, 0.0235), (0.0, 0.0, 0.0))
    flipped = CaseObject("concave", (0, 0, 1), (0.5, 0.0, 0.0235), (math.pi, 0.0, 0.0))
    probe_up = CaseObject("cube", (0, 0, 1), (0.5, 0.0225 + 0.012, 0.0235), (0, 0, 0))  # in the notch mouth
    probe_down = CaseObject("cube", (0, 0, 1), (0.5, -0.0225 - 0.012, 0.0235), (0, 0, 0))
    assert footprints.overlap(upright, probe_up).depth < footprints.overlap(upright, probe_down).depth
    assert footprints.overlap(flipped, probe_down).depth < footprints.overlap(flipped, probe_up).depth
