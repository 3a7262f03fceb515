"""Analytic graspability: image-level rules on synthetic masks, and calibration against real
simulated grasps (grasps it accepts above 0.8 succeed >= 95 % of the time)."""

from __future__ import annotations

import math
import time

import cv2
import numpy as np
import pytest

from more.world import AnalyticGrasp
from more.world.arrangements import generate_suite
from more.world.observation import Observation
from more.world.suites import paper_cases

H = W = 224


def obs_from(*rects: tuple[int, int, int, int], polys: tuple = ()) -> Observation:
    """Label 1 = target (first rect or first polygon), others 2, 3, ...; rects as (r0, c0, r1, c1)."""
    seg = np.zeros((H, W), np.int32)
    for k, (r0, c0, r1, c1) in enumerate(rects):
        seg[r0:r1, c0:c1] = k + 1
    for k, pts in enumerate(polys):
        cv2.fillPoly(seg, [np.asarray(pts, np.int32)], len(rects) + k + 1)
    height = np.where(seg > 0, 0.045, 0.0).astype(np.float32)
    return Observation(np.zeros((H, W, 3), np.uint8), height, seg)


def test_isolated_square_is_graspable_with_clearance():
    best = AnalyticGrasp().evaluate(obs_from((100, 100, 122, 122)))
    assert best.score == pytest.approx(1.2)
    assert abs(best.row - 110.5) <= 2 and abs(best.col - 110.5) <= 2


def test_invisible_target_scores_zero():
    best = AnalyticGrasp().evaluate(obs_from(polys=()))
    assert best.score == 0.0


def test_surrounded_square_is_not_graspable():
    target = (100, 100, 122, 122)
    ring = [(97, 60, 125, 98), (97, 124, 125, 160), (60, 97, 98, 125), (124, 97, 160, 125),
            (60, 60, 98, 98), (60, 124, 98, 160), (124, 60, 160, 98), (124, 124, 160, 160)]
    best = AnalyticGrasp().evaluate(obs_from(target, *ring))
    assert best.score <= 0.8


def test_neighbours_on_one_axis_leave_the_other_orientation():
    # blocks above and below (rows): the jaw must close along the columns (angle 0 or pi)
    o = obs_from((100, 100, 122, 122), (80, 95, 98, 127), (124, 95, 142, 127))
    best = AnalyticGrasp().evaluate(o)
    assert best.score > 0.8
    assert best.angle_index % 8 in (0, 7, 1)


def test_a_long_rect_is_only_grasped_across():
    # 45 x 22 px (9 x 4.5 cm): it fits the opening only across its short side (along the rows)
    best = AnalyticGrasp().evaluate(obs_from((100, 90, 122, 135)))
    assert best.score > 1.0 and best.angle_index % 8 in (3, 4, 5)


def test_slanted_faces_are_not_stable_contacts():
    # an isosceles right triangle: closing across its two sloped sides squeezes it out
    tri = [(90, 130), (112, 108), (134, 130)]  # (x=col, y=row): apex at row 108, base along row 130
    best = AnalyticGrasp().evaluate(obs_from(polys=(tri,)))
    # the accepted closing axis runs apex -> base (along the rows), never across the sloped sides
    assert best.score > 0.8 and abs(math.cos(best.angle)) < 0.2


def test_other_object_between_the_fingers_lowers_the_score():
    free = AnalyticGrasp().evaluate(obs_from((100, 100, 110, 110)))
    # a sliver of another object inside the window on every side, too thin to block the fingers
    crowded = AnalyticGrasp().evaluate(obs_from((100, 100, 110, 110), (93, 96, 117, 98), (93, 112, 117, 114),
                                                 (96, 93, 98, 117), (112, 93, 114, 117)))
    assert crowded.score <= 0.5 * free.score + 1e-9


def test_evaluation_cost_is_reported_by_the_benchmark_not_here():
    # smoke check of the full pipeline on a dense scene: returns a pixel on the target
    o = obs_from((100, 100, 122, 122), (70, 70, 99, 150))
    best = AnalyticGrasp().evaluate(o)
    assert o.seg[best.row, best.col] == 1


def _calibration_cases():
    cases = paper_cases("simple") + paper_cases("train")[:10] + generate_suite(7, 30, "easy")
    for case in cases:
        for k in range(min(4, len(case.objects))):
            yield case.switch_target(k) if k else case


@pytest.mark.slow  # executes every accepted grasp in PyBullet: ~30 s
def test_accepted_grasps_succeed_in_simulation(world):
    grasp = AnalyticGrasp()
    outcomes = []
    t0 = time.perf_counter()
    for case in _calibration_cases():
        world.load(case)
        obs = world.observe()
        best = grasp.evaluate(obs)
        if best.score > 0.8:
            outcomes.append(world.grasp(best.world_xy(), best.angle, best.surface_z(obs)).success)
    rate = float(np.mean(outcomes))
    print(f"calibration: {sum(outcomes)}/{len(outcomes)} accepted grasps succeed ({time.perf_counter() - t0:.1f} s)")
    assert len(outcomes) >= 60, "too few accepted grasps to calibrate"
    assert rate >= 0.95


def test_box_sums_match_the_sums_they_stand_for():
    from more.world.analytic_grasp import _box_sums

    rng = np.random.default_rng(3)
    image = (rng.random((60, 70)) < 0.3).astype(np.uint8)
    y, x = rng.integers(20, 40, 25), rng.integers(20, 50, 25)
    boxes = np.array([(-5, 5, -19, -9), (-5, 5, 9, 19), (-6, 6, -17, 17), (0, 0, 0, 0), (-2, 3, 1, 4)])
    got = _box_sums(cv2.integral(image), x, y, boxes)
    want = [[image[yy + a:yy + b + 1, xx + c:xx + d + 1].sum() for a, b, c, d in boxes]
            for yy, xx in zip(y, x, strict=True)]
    np.testing.assert_array_equal(got, want)
