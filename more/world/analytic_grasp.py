"""Analytic graspability from the heightmap: the GPN's post-checks without the network
(docs/REFERENCE.md §7), scored on the GPN's scale.

For each of the 8 distinct jaw orientations the neighbourhood of the target is rotated so the closing
axis runs along the columns, and for every target pixel as grasp centre:

* centre: only target pixels near the target's centroid are grasp centres;
* finger collision: any object pixel (target included) under either finger footprint
  (columns ±19..31 from the centre, rows ±5) makes the grasp infeasible -- the fingers need free
  table and the target must fit in the opening;
* one object only: other-object pixels in the 13 x 35 window between the fingers halve the score
  above 13*35/20 and zero it above 13*35/10.

A feasible grasp scores 0.9 plus up to 0.3 for clearance: the number of pixels by which the finger
footprints can grow on every side and stay free, up to ``clearance_px``. An infeasible one scores
at most 0.75, falling with the fraction of finger footprint that is occupied, so a push that frees
part of the footprint still raises the reward 0.2 * clip(q, 0, 1). The thresholds of docs/DESIGN.md §6 then
read: > 0.8 "the fingers fit" (execute), > 1.0 "they fit with >= 2 px (4 mm) to spare" (terminal
in planning). ``tests/test_grasp_analytic.py`` calibrates this against simulated grasps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from more.world.grasp import N_ORIENTATIONS, GraspEstimate
from more.world.observation import Observation


@dataclass(frozen=True)
class AnalyticGraspConfig:
    """Image-check constants, heightmap pixels (2 mm). Defaults from docs/REFERENCE.md §5 and §7."""

    finger_inner: int = 19
    """The finger footprint spans ``finger_inner..finger_outer`` px from the grasp centre along the
    closing axis, on both sides."""
    finger_outer: int = 31
    """See ``finger_inner``."""
    finger_half_width: int = 5
    """The finger footprint spans ± this many px across the closing axis."""
    window_half_rows: int = 6
    """Half height of the one-object window, px (13 x 35 px in all)."""
    window_half_cols: int = 17
    """Half width of the one-object window, px."""
    halve_fraction: float = 1 / 20
    """Other-object pixel fraction of the window that halves the score (1/20 in simulation)."""
    zero_fraction: float = 1 / 10
    """Other-object pixel fraction of the window that zeroes the score (1/10 in simulation)."""
    clearance_px: int = 4
    """Clearance, px, at which a feasible grasp reaches the top score."""
    feasible_score: float = 0.9
    """Score of a feasible grasp with no clearance to spare."""
    clearance_bonus: float = 0.3
    """What a feasible grasp gains at ``clearance_px`` of clearance (in proportion below it)."""
    infeasible_max: float = 0.75
    """An infeasible grasp scores ``infeasible_max * (1 - f) ** 2``, ``f`` the occupied fraction of its
    finger footprints."""
    centre_radius: float = 2.0
    """Grasp centres are the target pixels within this many px of the target's centroid. Off-centre
    grasps close on corners and slip (measured: a third of the > 1.0 grasps failed in sim when every
    target pixel was a candidate); the GPN learns this, the analytic check has to be told."""
    friction_slope: float = 0.3
    """Slope limit, below tan of the friction cone (pad-object friction 0.45, §1) to leave room for the
    2 mm rasterisation of a face."""
    unstable_factor: float = 0.5
    """A grasp whose pad, on either side, meets a face sloped more steeply than the friction cone (the
    target's outline at the pad's side edge protrudes more than ``friction_slope * finger_half_width``
    px beyond its outline at the pad's centre line) squeezes the target out, as with a triangle's two
    sloped sides; its score is multiplied by this factor."""


class AnalyticGrasp:
    """Grasp evaluator from object masks alone; no learning. See the module docstring."""

    def __init__(self, config: AnalyticGraspConfig | None = None) -> None:
        self.config = cfg = config or AnalyticGraspConfig()
        a, b, hw = cfg.finger_inner, cfg.finger_outer, cfg.finger_half_width
        # (dy0, dy1, dx0, dx1) of both fingers' footprints grown by 0..clearance_px, then the window
        self._finger_boxes = np.array([box for g in range(cfg.clearance_px + 1)
                                       for box in ((-hw - g, hw + g, -b - g, -a + g), (-hw - g, hw + g, a - g, b + g))])
        self._window_box = np.array([(-cfg.window_half_rows, cfg.window_half_rows,
                                      -cfg.window_half_cols, cfg.window_half_cols)])

    def evaluate(self, obs: Observation) -> GraspEstimate:
        """Best grasp of the target in ``obs`` (score 0 at the target's centre if it is not visible)."""
        cfg = self.config
        target = obs.target_mask
        rows, cols = np.nonzero(target)
        if rows.size == 0:
            return GraspEstimate(0.0, 0, 0, 0)
        d = np.hypot(rows - rows.mean(), cols - cols.mean())
        near = d <= max(cfg.centre_radius, float(d.min()))
        rows_c, cols_c = rows[near], cols[near]
        # prefer grasps near the target's middle among equals (deterministic, more stable in sim)
        tie = 1e-4 * d[near] / (1.0 + cfg.centre_radius)
        best = (-1.0, 0, 0)
        for i, rot, x, y in self._rotations(obs, rows_c, cols_c):
            q = self._scores(rot, x, y) - tie
            k = int(np.argmax(q))
            if q[k] > best[0]:
                best = (float(q[k]), i, k)
        score, i, k = best
        return GraspEstimate(score + float(tie[k]), int(rows_c[k]), int(cols_c[k]), i)

    def post_checks(self, obs: Observation, stability: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The GPN's post-processing factors (docs/REFERENCE.md §7) at every target pixel:
        ``(rows, cols, factor)`` with ``factor[i, k]`` for orientation i = 0..15 at pixel k: 0 when a
        finger footprint covers an object pixel (the target included), else 1, halved or zeroed by
        the one-object window. ``stability`` (our addition) also applies the friction-cone face test
        (``unstable_factor``): a network trained on minutes of data has seen too few wedges."""
        cfg = self.config
        rows, cols = np.nonzero(obs.target_mask)
        factor = np.zeros((N_ORIENTATIONS, rows.size))
        if rows.size == 0:
            return rows, cols, factor
        window = (2 * cfg.window_half_rows + 1) * (2 * cfg.window_half_cols + 1)
        half = N_ORIENTATIONS // 2
        for i, rot, x, y in self._rotations(obs, rows, cols):
            fingers = _box_sums(cv2.integral(rot[..., 0]), x, y, self._finger_boxes[:2]).sum(axis=1)
            others = _box_sums(cv2.integral(rot[..., 1]), x, y, self._window_box)[:, 0]
            f = np.where(fingers > 0, 0.0, 1.0)
            f = np.where(others > window * cfg.zero_fraction, 0.0, np.where(others > window * cfg.halve_fraction,
                                                                             0.5 * f, f))
            if stability:
                f = np.where(self._stable_contacts(rot[..., 2], x, y), f, cfg.unstable_factor * f)
            factor[i] = factor[i + half] = f
        return rows, cols, factor

    def _rotations(self, obs: Observation, rows: np.ndarray, cols: np.ndarray):
        """For each orientation 0..7: ``(i, rot, x, y)``, ``rot`` a crop around the target rotated so
        that orientation i's closing axis runs along the columns (channels: occupied, other objects,
        target; zero = free table outside the image) and (x, y) the rotated (col, row) of the grasp
        centres (rows, cols)."""
        cfg = self.config
        target = obs.target_mask
        occupied = obs.object_mask
        other = occupied & ~target
        # A square crop, large enough that every finger footprint of every target pixel stays inside
        # it after any rotation.
        tr, tc = np.nonzero(target)
        r0, r1, c0, c1 = tr.min(), tr.max(), tc.min(), tc.max()
        reach = cfg.finger_outer + cfg.clearance_px + cfg.finger_half_width + 2
        half = int(math.ceil(0.5 * math.hypot(r1 - r0, c1 - c0))) + reach + 1
        cr, cc = (r0 + r1) // 2, (c0 + c1) // 2
        crop = np.zeros((2 * half + 1, 2 * half + 1, 3), np.uint8)
        h, w = occupied.shape
        ys, ye = max(cr - half, 0), min(cr + half + 1, h)
        xs, xe = max(cc - half, 0), min(cc + half + 1, w)
        sub = (slice(ys - (cr - half), ye - (cr - half)), slice(xs - (cc - half), xe - (cc - half)))
        crop[sub[0], sub[1], 0] = occupied[ys:ye, xs:xe]
        crop[sub[0], sub[1], 1] = other[ys:ye, xs:xe]
        crop[sub[0], sub[1], 2] = target[ys:ye, xs:xe]
        pts = np.stack([cols - (cc - half), rows - (cr - half), np.ones_like(rows)], axis=1).astype(float)
        centre = (float(half), float(half))
        for i in range(N_ORIENTATIONS // 2):
            m = cv2.getRotationMatrix2D(centre, math.degrees(i * math.pi / (N_ORIENTATIONS // 2)), 1.0)
            rot = cv2.warpAffine(crop, m, crop.shape[1::-1], flags=cv2.INTER_NEAREST,
                                 borderMode=cv2.BORDER_CONSTANT, borderValue=0)
            xy = np.rint(pts @ m.T).astype(int)
            yield i, rot, xy[:, 0], xy[:, 1]

    def _scores(self, rot: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Scores of grasp centres (x = col, y = row) in ``rot`` (channels: occupied, other objects,
        target), a crop rotated so the jaw closes along the columns."""
        cfg = self.config
        # every finger footprint, grown by 0..clearance_px, in one gather: [n, grow, 2 fingers]
        fingers = _box_sums(cv2.integral(rot[..., 0]), x, y, self._finger_boxes).reshape(len(x), -1, 2).sum(axis=2)
        occ0 = fingers[:, 0]
        clearance = np.zeros(len(x))
        free = occ0 == 0
        for k in range(1, cfg.clearance_px + 1):
            free = free & (fingers[:, k] == 0)
            clearance += free
        area = (2 * cfg.finger_half_width + 1) * (cfg.finger_outer - cfg.finger_inner + 1) * 2
        q = np.where(occ0 == 0,
                     cfg.feasible_score + cfg.clearance_bonus * clearance / cfg.clearance_px,
                     cfg.infeasible_max * (1.0 - occ0 / area) ** 2)
        q = np.where(self._stable_contacts(rot[..., 2], x, y), q, cfg.unstable_factor * q)
        others = _box_sums(cv2.integral(rot[..., 1]), x, y, self._window_box)[:, 0]
        window = (2 * cfg.window_half_rows + 1) * (2 * cfg.window_half_cols + 1)
        return np.where(others > window * cfg.zero_fraction, 0.0,
                        np.where(others > window * cfg.halve_fraction, 0.5 * q, q))

    def _stable_contacts(self, target: np.ndarray, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """For grasp centres (x = col, y = row) in a frame where the jaw closes along the columns:
        True where, on both sides, the target's outline under the pad is flat enough (within the
        friction cone) or curves away from the pad's edges (a point or a convex side)."""
        hw = self.config.finger_half_width
        limit = self.config.friction_slope * hw
        on = target.astype(bool)
        has = on.any(axis=1)
        big = target.shape[1] * 4
        left = np.where(has, on.argmax(axis=1), big)  # each row's first and last target column
        right = np.where(has, target.shape[1] - 1 - on[:, ::-1].argmax(axis=1), -big)
        band = y[:, None] + np.arange(-hw, hw + 1)[None, :]
        ok = np.ones(len(x), bool)
        for ext, sign in ((left, 1), (right, -1)):
            prof = sign * ext[band]  # smaller = more outward on this side
            prof = np.where(np.abs(prof) >= big, np.inf, prof)
            edge = np.minimum(prof[:, 0], prof[:, -1])
            with np.errstate(invalid="ignore"):  # inf - inf where a band row holds no target: not a slope
                ok &= ~(prof[:, hw] - edge > limit)
        return ok


def _box_sums(s: np.ndarray, x: np.ndarray, y: np.ndarray, boxes: np.ndarray) -> np.ndarray:
    """``[n, len(boxes)]``: for each centre (x = col, y = row) the sums over the boxes rows
    y+dy0..y+dy1, cols x+dx0..x+dx1 (inclusive; ``boxes`` rows are (dy0, dy1, dx0, dx1)) of the image
    whose integral image is ``s``. One gather for every box and corner: the per-call cost of numpy,
    not the arithmetic, is what a few dozen centres pay. Every box must lie inside the image (the
    crops of ``_rotations`` are made so)."""
    stride = s.shape[1]
    dy0, dy1, dx0, dx1 = boxes.T
    corners = np.stack([(dy1 + 1) * stride + dx1 + 1, dy0 * stride + dx1 + 1,
                        (dy1 + 1) * stride + dx0, dy0 * stride + dx0], axis=1)  # [boxes, 4]
    v = s.ravel()[(y * stride + x)[:, None, None] + corners[None]]
    return v[..., 0] - v[..., 1] - v[..., 2] + v[..., 3]
