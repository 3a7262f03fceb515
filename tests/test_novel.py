"""Tests of more.world.novel: the novel object family, its tight arrangements and the cached suite."""

from __future__ import annotations

import itertools
import json
import math

import numpy as np
import pytest

from more.world import arrangements, cases, footprints, novel
from more.world.analytic_grasp import AnalyticGrasp
from more.world.blocks import CYLINDER_RADIUS, PALETTE, SHAPES
from more.world.cases import Case, CaseObject
from more.world.suites import adversarial_filter, two_push_filter
from more.world.workspace import WORKSPACE

SEED = 5
N_CASES = 2


@pytest.fixture(scope="module")
def suite_dir(tmp_path_factory):
    """The suite of ``SEED`` (in this process: workers=1) and what its filter (``two_push_filter``) said
    of each layout it was shown."""
    folder = tmp_path_factory.mktemp("novel") / f"novel-s{SEED}"
    verdicts: list[tuple[Case, bool]] = []

    def recording_filter(world, grasp):
        accept = two_push_filter(world, grasp)

        def check(case: Case) -> bool:
            verdicts.append((case, accept(case)))
            return verdicts[-1][1]

        return check

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(novel, "two_push_filter", recording_filter)
        suite = novel.novel_suite(SEED, N_CASES, folder, workers=1)
    return folder, suite, verdicts


def _area_centroid(parts) -> tuple[float, float, float]:
    """Area and centroid of disjoint polygons by triangle fans (independent of the module's formula)."""
    area = cx = cy = 0.0
    for part in parts:
        o = part[0]
        for a, b in itertools.pairwise(part[1:]):
            t = ((a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])) / 2
            area += t
            cx += t * (o[0] + a[0] + b[0]) / 3
            cy += t * (o[1] + a[1] + b[1]) / 3
    return area, cx / area, cy / area


def _kind_shapes(kind: str, n: int = 25) -> list:
    rng = np.random.default_rng(["convex", "L", "T", "notched", "cylinder", "ellipse"].index(kind))
    return [novel.novel_shape(rng, kind, f"n{i}") for i in range(n)]


@pytest.mark.parametrize("kind", novel.NOVEL_KINDS)
def test_shapes_are_what_they_claim(kind: str) -> None:
    shapes = _kind_shapes(kind)
    for s in shapes:
        assert 0.03 <= s.height <= 0.06
        assert all(cases.convex_problem(p) == "" for p in s.parts)  # every part a convex polygon
        area, cx, cy = _area_centroid(s.parts)
        assert area > 0  # counter-clockwise
        assert 6e-4 <= area <= 5e-3 and abs(cx) < 1e-9 and abs(cy) < 1e-9  # origin = area centroid
        assert novel.MIN_WIDTH <= novel.width(s) <= novel.MAX_WIDTH  # fits the gripper one way
        assert s.name not in SHAPES and s.kind == "mesh"
        if kind == "convex":
            assert len(s.parts) == 1 and 4 <= len(s.parts[0]) <= 8 and s.outline is None
            assert 0.04 <= 2 * footprints.radius(s) <= 0.08
        elif kind in ("L", "T", "notched"):
            assert len(s.parts) == (3 if kind == "notched" else 2)
            assert cases.convex_problem(s.footprint) == "not convex (split it into convex parts with '/')"
            assert _area_centroid([s.footprint])[0] == pytest.approx(area, rel=0.01)  # the outline: their union
            assert 0.06 - 1e-9 <= np.ptp(np.concatenate(s.parts), axis=0).max() <= 0.10 + 1e-9  # 6-10 cm long
        else:
            r = np.hypot(*np.asarray(s.parts[0]).T)
            assert len(s.parts) == 1 and len(s.parts[0]) == novel.ROUND_SIDES
            assert 0.015 - 1e-9 <= r.min() and r.max() <= 0.032 + 1e-9
            if kind == "cylinder":
                assert np.ptp(r) < 1e-9 and abs(r[0] - CYLINDER_RADIUS) >= 0.002 - 1e-9
            else:
                assert r.max() / r.min() > 1.2
    assert len({s.parts for s in shapes}) == len(shapes)  # random, not one shape again and again
    with pytest.raises(ValueError):
        novel.novel_shape(np.random.default_rng(0), "cube", "n0")


def test_width_is_the_narrowest_extent() -> None:
    assert novel.width(SHAPES["rect"]) == pytest.approx(0.045)
    assert novel.width(SHAPES["concave"]) == pytest.approx(0.045)
    assert novel.width(SHAPES["triangle"]) == pytest.approx(0.045)  # the base's height is its narrowest


def test_layouts_are_seeded_and_distinct() -> None:
    a = cases.dumps(novel.novel_case(SEED, 0))
    assert a == cases.dumps(novel.novel_case(SEED, 0))
    assert a != cases.dumps(novel.novel_case(SEED + 1, 0))
    assert a != cases.dumps(novel.novel_case(SEED, 1))
    rng = np.random.default_rng(3)
    assert novel.generate_novel(rng, 7) != novel.generate_novel(rng, 7)
    for n in (0, len(PALETTE) + 1):
        with pytest.raises(ValueError):
            novel.generate_novel(np.random.default_rng(0), n)


def test_generated_layouts_are_valid_and_tight() -> None:
    (x0, x1), (y0, y1), _ = WORKSPACE.bounds
    for i in range(6):
        case = novel.novel_case(SEED, i)
        objs = case.objects
        assert case.name == f"novel-{i:03d}" and novel.OBJECTS[0] <= len(objs) <= novel.OBJECTS[1]
        cases.check_overlaps(objs)
        assert [o.shape for o in objs] == [f"n{k}" for k in range(len(objs))]
        colours = [tuple(round(255 * c) for c in o.rgb) for o in objs]
        assert colours[0] == PALETTE[0] and PALETTE[0] not in colours[1:] and len(set(colours)) == len(objs)
        margin = arrangements.EDGE_MARGIN if i % 2 else novel.MARGIN  # odd cases: the target by an edge
        for o in objs:
            assert o.custom is not None and o.position[2] == pytest.approx(o.custom.height / 2 + 0.001)
            assert o.euler[:2] == (0.0, 0.0)
            pts = np.concatenate(footprints.footprint(o))
            assert pts[:, 0].min() >= x0 + margin - 1e-9 and pts[:, 0].max() <= x1 - margin + 1e-9
            assert pts[:, 1].min() >= y0 + margin - 1e-9 and pts[:, 1].max() <= y1 - margin + 1e-9
        for k in range(1, len(objs)):  # each slid in until it met an earlier one at its gap (1-4 mm)
            nearest = min(footprints.footprint_distance(objs[k], objs[j]) for j in range(k))
            assert 0.001 - 1e-9 <= nearest <= 0.004 + 1e-4 + 1e-9
        touching = [o for o in objs[1:] if footprints.footprint_distance(objs[0], o) <= 0.004 + 1e-4]
        assert len(touching) >= 4
        x, y = case.target.position[:2]
        if i % 2:  # within one push of falling off a side (arrangements.EDGE)
            side = min(x - x0, x1 - x, y - y0, y1 - y)
            assert arrangements.EDGE[0] - 1e-9 <= side <= arrangements.EDGE[1] + 1e-9
        else:
            assert math.dist((x, y), WORKSPACE.center) <= 0.04


def test_packing_measures_the_outline_near_neighbours() -> None:
    def cube(x: float, y: float, rgb=(0.5, 0.5, 0.5)) -> CaseObject:
        return CaseObject("cube", rgb, (x, y, 0.0235), (0, 0, 0))

    alone = novel.packing(Case((cube(0.5, 0.0),)))
    assert alone.enclosed == 0 and alone.neighbours == 0 and alone.gap == math.inf
    # a cube 5 mm beside it hems in the facing side and 5 mm of each side next to it: (45 + 10) / 180
    pair = novel.packing(Case((cube(0.5, 0.0), cube(0.5 + 0.045 + 0.005, 0.0))))
    assert pair.enclosed == pytest.approx(55 / 180, abs=0.005)
    assert pair.neighbours == 1 and pair.gap == pytest.approx(0.005)
    far = novel.packing(Case((cube(0.5, 0.0), cube(0.5 + 0.045 + 0.025, 0.0))))
    assert far.enclosed == 0 and far.neighbours == 0


def test_novel_layouts_hem_in_the_target_more_than_the_adversarial_ones() -> None:
    new = [novel.packing(novel.novel_case(SEED, i)) for i in range(8)]
    old = [novel.packing(arrangements.generate_case(SEED, 2 * i, "adversarial")) for i in range(8)]
    assert np.mean([p.enclosed for p in new]) >= np.mean([p.enclosed for p in old])
    assert np.mean([p.neighbours for p in new]) >= 4


def test_suite_round_trips_and_is_cached(suite_dir, tmp_path, monkeypatch) -> None:
    folder, suite, _ = suite_dir
    assert [c.name for c in suite] == [f"novel-{i:03d}" for i in range(N_CASES)]
    assert json.loads((folder / "manifest.json").read_text())["novel"] == N_CASES
    for case in suite:
        cases.check_overlaps(case.objects)
        cases.save(case, tmp_path / f"{case.name}.txt")
        back = cases.load(tmp_path / f"{case.name}.txt")
        assert back == case and cases.dumps(back) == cases.dumps(case)
        assert cases.load(folder / f"{case.name}.txt") == case

    def no_generation(*args, **kwargs):
        raise AssertionError("a cached suite was generated again")

    monkeypatch.setattr(novel, "Fanout", no_generation)
    assert novel.novel_suite(SEED, N_CASES, folder) == suite
    assert novel.novel_suite(SEED, 1, folder) == suite[:1]  # fewer cases of the same suite: read too
    assert novel.novel_suite(seed=SEED, n=1, folder=str(folder)) == suite[:1]  # as conf/cases/novel_hard.yaml
    with pytest.raises(TypeError):
        novel.novel_suite(SEED, 1, folder, n=1)
    with pytest.raises(AssertionError):
        novel.novel_suite(SEED + 1, N_CASES, folder)  # another seed is not this suite
    monkeypatch.undo()
    again = novel.novel_suite(SEED, 1, tmp_path / "fresh", workers=1)  # case 0 the same whatever the count
    assert [cases.dumps(c) for c in again] == [cases.dumps(suite[0])]


def test_suite_cases_settle_and_need_a_push(suite_dir, world) -> None:
    _, suite, verdicts = suite_dir
    assert [case for case, ok in verdicts if ok] == suite  # every case passed the filter, in order
    grasp = AnalyticGrasp()
    for case in suite:
        world.load(case)
        assert not world.blown_up() and world.outside() == ()
        start = np.array([o.position for o in case.objects])
        assert np.abs(world.positions() - start).max() < 0.005  # settled where it was laid out
        assert grasp.evaluate(world.observe()).score <= 0.8  # the target is boxed in: push first


def test_filter_refuses_a_free_target(world) -> None:
    accept = adversarial_filter(world, AnalyticGrasp())
    free = novel.generate_novel(np.random.default_rng(1), 1)
    assert not accept(free)
    world.load(free)
    assert AnalyticGrasp().evaluate(world.observe()).score > 0.8


def test_the_suites_filter_refuses_a_target_that_one_push_frees(world) -> None:
    """The hard suite's first cases (``generate_case`` under the hard suite's filter): no grasp frees
    either target where it stands; one of the sampler's pushes frees adv-001's, so the novel suite's
    filter refuses it, and none frees adv-000's: accepted."""
    grasp = AnalyticGrasp()
    hard = [arrangements.generate_case(0, i, "adversarial", accept=adversarial_filter(world, grasp)) for i in (0, 1)]
    assert [c.name for c in hard] == ["adv-000", "adv-001"]
    assert [adversarial_filter(world, grasp)(c) for c in hard] == [True, True]
    assert [two_push_filter(world, grasp)(c) for c in hard] == [True, False]
