"""PPN frame and labels (docs/REFERENCE.md §10) against hand-computed maps."""

import numpy as np
import pytest

from more.learning.ppn.labels import (
    COLLISION_WEIGHT,
    OFFSET,
    PADDED,
    THIN_AIR_WEIGHT,
    PushGeometry,
    label_maps,
    ppn_input,
    read_values,
    start_in_push_frame,
    to_push_frame,
)


def scene() -> np.ndarray:
    """A 20x20 obstacle (label value 60) right of the push start and the target (255) further away."""
    objects = np.zeros((224, 224), np.uint8)
    objects[100:120, 130:150] = 60
    objects[30:40, 30:40] = 255
    return objects


def brute_force(objects: np.ndarray, start_rc: tuple[int, int], label: float, visits: int):
    """The §10 rules written pixel by pixel, for a push pointing to +col (no rotation)."""
    occ = np.zeros((PADDED, PADDED), bool)
    occ[OFFSET:OFFSET + 224, OFFSET:OFFSET + 224] = objects > 0
    target = np.zeros((PADDED, PADDED))
    weight = np.zeros((PADDED, PADDED))
    r0, c0 = start_rc
    w = min(visits, 50)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            target[r0 + dr, c0 + dc] = max(label, 0.0)
            weight[r0 + dr, c0 + dc] = w if dr == dc == 0 else w / 2
    for r in range(PADDED):
        for c in range(PADDED):
            if occ[max(r - 8, 0):r + 8, max(c - 5, 0):c + 6].any():
                target[r, c], weight[r, c] = 0.0, 0.001
            if not occ[max(r - 8, 0):r + 8, c:c + 56].any():
                target[r, c], weight[r, c] = 0.0, 0.0001
    return target, weight


def test_labels_equal_hand_computed_maps_for_a_rightward_push():
    objects = scene()
    push = PushGeometry(110, 110, 110, 160)  # pointing +col: the push frame is the padded image
    assert push.degrees == 0.0
    assert start_in_push_frame(push) == pytest.approx((158.0, 158.0))
    target, weight = label_maps(objects, push, 0.7, 80)
    want_t, want_w = brute_force(objects, (158, 158), 0.7, 80)
    np.testing.assert_allclose(target, want_t, atol=1e-7)
    np.testing.assert_allclose(weight, want_w, atol=1e-7)
    # the patch: the visit count capped at 50, half on the ring; the obstacle ahead keeps it alive
    assert weight[158, 158] == 50 and weight[157, 157] == 25 and target[159, 157] == pytest.approx(0.7)
    assert weight[158, 180] == pytest.approx(COLLISION_WEIGHT)  # right on the obstacle
    assert weight[158, 30] == pytest.approx(THIN_AIR_WEIGHT)  # nothing ahead
    assert weight[158, 130] == 0.0  # free, and the obstacle within 55 px ahead: unlabelled
    assert weight[158, 120] == pytest.approx(THIN_AIR_WEIGHT)  # the obstacle starts 58 px ahead


def test_negative_label_and_few_visits():
    objects = scene()
    target, weight = label_maps(objects, PushGeometry(110, 110, 110, 160), -0.3, 3)
    assert target[157:160, 157:160].max() == 0.0
    assert weight[158, 158] == 3 and weight[158, 159] == 1.5


def test_rotation_makes_the_push_point_right():
    # pushing down (+row): theta = 90 degrees, on-screen counter-clockwise
    push = PushGeometry(60, 112, 110, 112)
    assert push.degrees == pytest.approx(90.0)
    # by hand: M = [[0, 1, 0], [-1, 0, 319]] maps padded (x = 160, y = 108) to (x = 108, y = 159)
    assert start_in_push_frame(push) == pytest.approx((159.0, 108.0))
    end = PushGeometry(110, 112, 160, 112)  # a push starting where the first ends, same direction
    r0, c0 = start_in_push_frame(push)
    r1, c1 = start_in_push_frame(end)
    assert r1 == pytest.approx(r0) and c1 - c0 == pytest.approx(50.0)
    # an object straight below the start ends up straight right of it in the push frame
    objects = np.zeros((224, 224), np.uint8)
    objects[80:90, 107:118] = 60
    rot = to_push_frame(objects, push.degrees)
    rows, cols = np.nonzero(rot)
    assert abs(rows.mean() - r0) < 1.5 and 20 <= cols.min() - c0 <= 21
    # and its labels are the rightward push's labels of the rotated image
    target, weight = label_maps(objects, push, 0.5, 10)
    assert weight[159, 108] == 10 and target[159, 108] == pytest.approx(0.5)
    assert weight[159, 130] == pytest.approx(COLLISION_WEIGHT)
    assert weight[159, 140] == pytest.approx(THIN_AIR_WEIGHT)  # past the object: nothing ahead


def test_ppn_input_channels_and_scaled_frame():
    objects = scene()
    target = np.where(objects == 255, 255, 0).astype(np.uint8)
    pushes = [PushGeometry(110, 110, 110, 160), PushGeometry(60, 112, 110, 112)]
    x = ppn_input(target, objects, pushes)
    assert x.shape == (2, 2, PADDED, PADDED) and x.dtype == np.float32
    assert x[0, 0].max() == 1.0
    np.testing.assert_allclose(np.unique(x[0, 1]), [0.0, 60 / 255, 1.0], rtol=1e-6)
    np.testing.assert_allclose(x[0, 1, OFFSET:OFFSET + 224, OFFSET:OFFSET + 224], objects / 255.0, rtol=1e-6)
    half = ppn_input(target, objects, pushes, 160)
    assert half.shape == (2, 2, 160, 160)
    r, c = start_in_push_frame(pushes[1], 160)
    assert (r, c) == pytest.approx((79.25, 53.75))  # the 320 frame's point, halved about the centre
    assert np.count_nonzero(half[1, 1]) == pytest.approx(np.count_nonzero(x[1, 1]) / 4, rel=0.1)


def test_read_values_takes_the_window_max_at_the_rotated_start():
    pushes = [PushGeometry(110, 110, 110, 160), PushGeometry(60, 112, 110, 112)]
    out = np.zeros((2, PADDED, PADDED), np.float32)
    out[0, 158 + 3, 158 - 3] = 0.9  # inside the 7x7 window
    out[0, 158, 158 + 4] = 5.0  # just outside
    out[1, 159, 108] = 0.4
    np.testing.assert_allclose(read_values(out, pushes), [0.9, 0.4])
