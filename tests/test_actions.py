"""Push candidate sampling (docs/REFERENCE.md §6) on synthetic segmentation images, no simulator."""

from __future__ import annotations

import itertools
import math

import cv2
import numpy as np
import pytest

from more.world.observation import Observation
from more.world.pushes import Push, SamplerConfig, presence_map, sample_pushes
from more.world.workspace import WORKSPACE

SIZE = 224


def observation(seg: np.ndarray) -> Observation:
    return Observation(
        color=np.zeros((SIZE, SIZE, 3), np.uint8), height=np.zeros((SIZE, SIZE), np.float32), seg=seg
    )


def blank() -> np.ndarray:
    return np.zeros((SIZE, SIZE), np.int32)


def add_rect(seg: np.ndarray, label: int, rows: tuple[int, int], cols: tuple[int, int]) -> np.ndarray:
    """Fill rows[0]..rows[1] x cols[0]..cols[1] (inclusive pixels) with ``label``."""
    cv2.rectangle(seg, (cols[0], rows[0]), (cols[1], rows[1]), label, thickness=-1)
    return seg


def add_rotated(
    seg: np.ndarray, label: int, centre_rc: tuple[float, float], size: tuple[float, float], deg: float
):
    corners = cv2.boxPoints(((centre_rc[1], centre_rc[0]), size, deg)).round().astype(np.int32)
    cv2.fillPoly(seg, [corners], label)
    return seg


def clutter() -> np.ndarray:
    """Five separated objects of different shapes and orientations."""
    seg = blank()
    add_rect(seg, 1, (60, 89), (60, 89))
    add_rotated(seg, 2, (70, 160), (20, 40), 30)
    add_rotated(seg, 3, (150, 70), (15, 35), -60)
    add_rect(seg, 4, (140, 159), (130, 179))
    cv2.fillPoly(seg, [np.array([[110, 110], [130, 100], [125, 125]], np.int32)], 5)  # (x=col, y=row)
    return seg


def centroid(seg: np.ndarray, label: int) -> np.ndarray:
    """Mean (row, col) of the object's pixels."""
    return np.argwhere(seg == label).mean(axis=0)


def min_distance(point: tuple[int, int], mask: np.ndarray) -> float:
    pixels = np.argwhere(mask)
    return float(np.hypot(*(pixels - np.asarray(point)).T).min())


def gap(a: float, b: float) -> float:
    d = abs(a - b) % (2 * math.pi)
    return min(d, 2 * math.pi - d)


def aim_angle(push: Push, seg: np.ndarray) -> float:
    """Image-plane angle from the push's start to its object's pixel centroid."""
    d = centroid(seg, push.label) - np.asarray(push.start)
    return math.atan2(d[0], d[1])


def window_pixels(push: Push, presence: np.ndarray, shrink: float = 0.25) -> int:
    """Object pixels within +-7 along x +-9 across the push around its start (shrunk by ``shrink`` px
    against the rounding of the end point)."""
    pixels = np.argwhere(presence) - np.asarray(push.start)
    u = np.asarray(push.direction)
    along = pixels @ u
    across = pixels[:, 1] * u[0] - pixels[:, 0] * u[1]
    return int(((np.abs(along) <= 7 - shrink) & (np.abs(across) <= 9 - shrink)).sum())


def test_push_geometry_and_world_conversion():
    push = Push(start=(20, 30), end=(20, 80), label=2)
    assert push.direction == pytest.approx((0.0, 1.0))
    assert push.angle == pytest.approx(0.0)
    assert Push(start=(20, 30), end=(70, 30), label=2).angle == pytest.approx(math.pi / 2)
    assert Push(start=(20, 30), end=(-10, 0), label=2).angle == pytest.approx(-3 * math.pi / 4)
    start_xy, end_xy = push.to_world()
    assert start_xy == pytest.approx((0.276 + 0.002 * 20, -0.224 + 0.002 * 30))
    assert end_xy == pytest.approx((0.276 + 0.002 * 20, -0.224 + 0.002 * 80))
    assert np.array_equal(push.to_world(WORKSPACE)[1], WORKSPACE.pix_to_world((20, 80)))


def test_isolated_square_gives_axis_and_contour_candidates():
    seg = add_rect(blank(), 1, (97, 126), (97, 126))
    pushes = sample_pushes(observation(seg), np.random.default_rng(0))
    assert 4 <= len(pushes) <= 8
    assert {p.label for p in pushes} == {1}
    angles = [p.angle for p in pushes]
    # A square's principal angle is 0, so the axis candidates push along -col, +col, -row, +row.
    for axis in (0.0, math.pi / 2, -math.pi / 2, math.pi):
        assert min(gap(a, axis) for a in angles) < 0.05
    for push in pushes:
        assert 8.0 <= min_distance(push.start, seg > 0) <= 12.0


def test_pushes_start_clear_and_aim_at_their_object():
    seg = clutter()
    pushes = sample_pushes(observation(seg), np.random.default_rng(0))
    per_object = {label: [p for p in pushes if p.label == label] for label in range(1, 6)}
    for label, own in per_object.items():
        assert 4 <= len(own) <= 8, label
    presence = presence_map(seg)
    for push in pushes:
        assert seg[push.start] == 0
        # ~10 px beyond its own object; other objects are only kept out of the check window of the
        # median-blurred presence map (which rounds off sharp corners such as the triangle's).
        assert 8.0 <= min_distance(push.start, seg == push.label) <= 13.0
        assert abs(push.length - 50.0) <= 1.0
        assert gap(push.angle, aim_angle(push, seg)) < 0.1
        assert window_pixels(push, presence) == 0


def test_directions_of_one_object_are_spread():
    seg = clutter()
    for gap_rad, spread in ((0.75, True), (0.3, False)):
        pushes = sample_pushes(
            observation(seg), np.random.default_rng(0), SamplerConfig(min_direction_gap=gap_rad)
        )
        smallest = min(
            gap(aim_angle(a, seg), aim_angle(b, seg))
            for label in range(1, 6)
            for a, b in itertools.combinations([p for p in pushes if p.label == label], 2)
        )
        # The 0.06 rad allow for the rounding of starts that lie >= 20 px from the centroid.
        assert (smallest > 0.75 - 0.06) is spread, (gap_rad, smallest)


def _minus_col_pushes(pushes: list[Push]) -> list[Push]:
    """Label-1 pushes that run towards -col (from the right-hand side of object 1)."""
    return [p for p in pushes if p.label == 1 and gap(p.angle, math.pi) < 0.3]


def test_neighbour_shifts_or_drops_starts():
    # Object 1 spans cols 80..109; a neighbour begins 6 px to its right, at col 116.
    alone = add_rect(blank(), 1, (90, 129), (80, 109))
    thin = add_rect(alone.copy(), 2, (80, 139), (116, 120))  # 5 px wide: cleared by the 2nd retry
    thick = add_rect(alone.copy(), 2, (80, 139), (116, 140))  # 25 px wide: every retry blocked

    rng = np.random.default_rng(0)
    free = _minus_col_pushes(sample_pushes(observation(alone), rng))
    assert free and all(110 < p.start[1] <= 121 for p in free)  # ~10 px beyond col 109

    for seg in (thin, thick):
        pushes = sample_pushes(observation(seg), rng)
        assert pushes
        presence = presence_map(seg)
        for push in pushes:
            assert seg[push.start] == 0
            assert window_pixels(push, presence) == 0

    shifted = _minus_col_pushes(sample_pushes(observation(thin), rng))
    assert shifted and all(p.start[1] >= 128 for p in shifted)  # moved 10 px, past the thin neighbour
    assert sorted(p.start[1] - 10 for p in shifted) == sorted(p.start[1] for p in free)
    assert _minus_col_pushes(sample_pushes(observation(thick), rng)) == []


def test_starts_near_the_border_are_rejected():
    seg = blank()
    add_rect(seg, 1, (20, 49), (100, 129))  # top-side starts would land near row 9
    add_rect(seg, 2, (180, 205), (180, 205))  # bottom/right-side starts would land near 216
    obs = observation(seg)
    pushes = sample_pushes(obs, np.random.default_rng(0))
    assert {p.label for p in pushes} == {1, 2}
    for push in pushes:
        assert 15 < push.start[0] < SIZE - 15 and 15 < push.start[1] < SIZE - 15

    # Without the border rule those starts exist, so the assertion above is a real constraint.
    loose = sample_pushes(obs, np.random.default_rng(0), SamplerConfig(border=0))
    assert len(loose) > len(pushes)
    assert any(p.start[0] <= 15 for p in loose) and any(max(p.start) >= SIZE - 15 for p in loose)


def test_shuffle_is_seeded():
    obs = observation(clutter())
    first = sample_pushes(obs, np.random.default_rng(7))
    assert first == sample_pushes(obs, np.random.default_rng(7))
    other = sample_pushes(obs, np.random.default_rng(8))
    assert other != first and sorted(other, key=repr) == sorted(first, key=repr)

    ordered = sample_pushes(obs, np.random.default_rng(7), SamplerConfig(shuffle=False))
    assert ordered == sample_pushes(obs, np.random.default_rng(8), SamplerConfig(shuffle=False))
    assert [p.label for p in ordered] == sorted(p.label for p in ordered)
    assert sorted(ordered, key=repr) == sorted(first, key=repr)


def test_tiny_objects_give_no_pushes():
    seg = blank()
    add_rect(seg, 1, (50, 52), (50, 52))  # 3x3 pixels: contour area 4
    add_rect(seg, 2, (100, 103), (150, 153))  # 4x4 pixels: contour area 9
    add_rect(seg, 3, (150, 154), (100, 104))  # 5x5 pixels: contour area 16
    pushes = sample_pushes(observation(seg), np.random.default_rng(0))
    assert pushes and {p.label for p in pushes} == {3}
    assert sample_pushes(observation(blank()), np.random.default_rng(0)) == []
