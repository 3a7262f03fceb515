"""Push candidate sampling (docs/REFERENCE.md §6).

Every pixel coordinate here is a heightmap pixel ``(row, col)`` (row = world x, column = world y, 2 mm
per pixel, see :mod:`more.world.workspace`). OpenCV returns contour points as ``(x = col, y = row)``; they
are flipped to ``(row, col)`` right after ``cv2.findContours`` and never used in OpenCV order again.
Angles are radians in the OpenCV image plane, ``atan2(d_row, d_col)`` (:func:`image_angle`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace, image_angle


@dataclass(frozen=True)
class Push:
    """One straight push of the fingertip across the table (docs/REFERENCE.md §0 "action tuple").

    Attributes:
        start: heightmap pixel ``(row, col)`` where the fingertip is lowered; always on the image.
        end: heightmap pixel ``(row, col)`` where the push stops; may lie outside the image.
        label: ``Observation.seg`` label of the object the push was aimed at.
    """

    start: tuple[int, int]
    end: tuple[int, int]
    label: int

    @property
    def direction(self) -> tuple[float, float]:
        """Unit push direction ``(d_row, d_col)``, pixels, from ``start`` to ``end``."""
        d_row = float(self.end[0] - self.start[0])
        d_col = float(self.end[1] - self.start[1])
        norm = math.hypot(d_row, d_col)
        return (d_row / norm, d_col / norm)

    @property
    def angle(self) -> float:
        """Push direction in radians, OpenCV image plane: ``atan2(d_row, d_col)``, 0 = +col, pi/2 = +row."""
        return image_angle(self.direction)

    @property
    def length(self) -> float:
        """Distance from ``start`` to ``end`` in pixels."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    def to_world(self, workspace: Workspace = WORKSPACE) -> tuple[np.ndarray, np.ndarray]:
        """``(start_xy, end_xy)``: the pixel corners of start and end as world (x, y), metres."""
        return workspace.pix_to_world(self.start), workspace.pix_to_world(self.end)


@dataclass(frozen=True)
class SamplerConfig:
    """Constants of the push sampler; the defaults are the reference's (docs/REFERENCE.md §6, step numbers).

    Lengths are heightmap pixels (2 mm), angles radians.

    Attributes:
        min_contour_area: objects whose largest contour encloses less are skipped (step 1).
        axis_offset: distance of the four principal-axis reference points from the centroid (step 3).
        min_direction_gap: an accepted direction differs from all others by more than this (step 4).
        push_radius: half width of the band around the push axis that measures the object (step 5).
        start_margin: clearance of the start beyond the object's outline in that band (step 5).
        border: a start must satisfy ``border < r < H - border`` and ``border < c < W - border``
            (15 < r, c < 209 on the 224 px heightmap, step 6).
        crop_size: side of the presence-map crop around the start (step 6).
        check_half_along: half length of the window that must be empty, along the push (step 6).
        check_half_across: half width of that window, across the push (step 6).
        retry_offsets: further outward moves of a blocked start, tried in order (step 6).
        push_length: distance from start to end (step 7).
        presence_blur: median-blur kernel of the object-presence map (docs/REFERENCE.md §4).
        presence_threshold: a blurred presence value above this counts as an object (§4).
        shuffle: shuffle the candidates with the caller's generator (step 8).
    """

    min_contour_area: float = 10.0
    axis_offset: float = 2.0
    min_direction_gap: float = 0.75
    push_radius: float = 8.0
    start_margin: float = 10.0
    border: int = 15
    crop_size: int = 31
    check_half_along: int = 7
    check_half_across: int = 9
    retry_offsets: tuple[float, ...] = (5.0, 10.0)
    push_length: float = 50.0
    presence_blur: int = 5
    presence_threshold: int = 20
    shuffle: bool = True


DEFAULT_SAMPLER = SamplerConfig()


def presence_map(seg: np.ndarray, config: SamplerConfig = DEFAULT_SAMPLER) -> np.ndarray:
    """``[H, W]`` bool object-presence map: any object in ``seg``, median-blurred, thresholded (§4).

    The reference thresholds the grey colour image; black table and bright blocks make that the same
    as the object mask, which is used here so the sampler does not depend on object colours.
    """
    mask = np.where(seg > 0, 255, 0).astype(np.uint8)
    return cv2.medianBlur(mask, config.presence_blur) > config.presence_threshold


def sample_pushes(
    obs: Observation, rng: np.random.Generator, config: SamplerConfig = SamplerConfig()
) -> list[Push]:
    """Push candidates for every object in ``obs.seg`` (docs/REFERENCE.md §6 steps 1-8).

    Args:
        obs: observation whose ``seg`` labels the objects (0 = none); colour and height are not read.
        rng: generator used only for the final shuffle (``config.shuffle``).
        config: sampler constants.

    Returns:
        Pushes grouped by object in increasing label order (axis candidates first, then contour
        candidates in contour order), shuffled with ``rng`` when ``config.shuffle``.
    """
    seg = np.asarray(obs.seg)
    starts, refs, labels = [], [], []
    for label, box in _object_boxes(seg):
        contour = _largest_contour(seg, label, box, config.min_contour_area)
        if contour is None:
            continue
        centroid, obj_refs = _reference_points(contour, config)
        starts.append(_place_starts(contour, centroid, obj_refs, config))
        refs.append(obj_refs)
        labels.append(np.full(len(obj_refs), label))
    if not starts:
        return []

    start, end, ok = _validate(np.concatenate(starts), np.concatenate(refs), seg, config)
    label = np.concatenate(labels)
    pushes = [
        Push(start=(int(s[0]), int(s[1])), end=(int(e[0]), int(e[1])), label=int(lab))
        for s, e, lab in zip(start[ok], end[ok], label[ok], strict=True)
    ]
    if config.shuffle:
        pushes = [pushes[i] for i in rng.permutation(len(pushes))]
    return pushes


def _object_boxes(seg: np.ndarray) -> list[tuple[int, tuple[int, int, int, int]]]:
    """``(label, (r_min, r_max, c_min, c_max))`` for each positive label, inclusive pixel bounds."""
    flat = seg.ravel()
    idx = np.flatnonzero(flat > 0)
    if idx.size == 0:
        return []
    labels = flat[idx]
    order = np.argsort(labels, kind="stable")
    labels, idx = labels[order], idx[order]
    unique, first = np.unique(labels, return_index=True)
    rows, cols = np.divmod(idx, seg.shape[1])
    boxes = zip(
        np.minimum.reduceat(rows, first),
        np.maximum.reduceat(rows, first),
        np.minimum.reduceat(cols, first),
        np.maximum.reduceat(cols, first),
        strict=True,
    )
    return [(int(lab), tuple(int(v) for v in box)) for lab, box in zip(unique, boxes, strict=True)]


def _largest_contour(
    seg: np.ndarray, label: int, box: tuple[int, int, int, int], min_area: float
) -> np.ndarray | None:
    """Step 1: the largest external contour of ``label``, every boundary pixel, as ``[N, 2]`` (row, col)
    float; None when its area is below ``min_area``."""
    r0, r1, c0, c1 = box
    # Work on the object's bounding box with a 1 px empty frame: same contours as the full image
    # (OpenCV offsets them back), at a fraction of the cost.
    sub = np.zeros((r1 - r0 + 3, c1 - c0 + 3), dtype=np.uint8)
    sub[1:-1, 1:-1] = seg[r0 : r1 + 1, c0 : c1 + 1] == label
    contours, _ = cv2.findContours(sub, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE, offset=(c0 - 1, r0 - 1))
    if not contours:
        return None
    areas = [cv2.contourArea(c) for c in contours]
    best = int(np.argmax(areas))
    if areas[best] < min_area:
        return None
    return contours[best].reshape(-1, 2)[:, ::-1].astype(float)  # OpenCV (x, y) -> (row, col)


def _angle_gap(a: np.ndarray, b: np.ndarray | float) -> np.ndarray:
    """Absolute difference of angles ``a`` and ``b`` in radians, with wrap-around, in [0, pi]."""
    d = np.abs(np.asarray(a) - b) % (2 * np.pi)
    return np.minimum(d, 2 * np.pi - d)


def _reference_points(contour: np.ndarray, config: SamplerConfig) -> tuple[np.ndarray, np.ndarray]:
    """Steps 2-4: the centroid ``(row, col)`` and the reference points ``[K, 2]`` (row, col) that the
    pushes aim through: four axis points, then the accepted contour points in contour order."""
    # Step 2: contour moments (OpenCV x = col, y = row), rounded; the moment ratios are orientation-free.
    moments = cv2.moments(np.ascontiguousarray(contour[:, ::-1], dtype=np.int32).reshape(-1, 1, 2))
    m00 = moments["m00"]
    centroid = np.array([round(moments["m01"] / m00), round(moments["m10"] / m00)], dtype=float)
    # PCA of the contour points: the major axis of their 2x2 covariance in closed form, as an image-plane
    # angle (x = col, y = row). It is defined modulo pi, which the symmetric axis points below absorb;
    # an isotropic outline (a square) gets phi = 0.
    centred = contour - contour.mean(axis=0)
    s_rr, s_cc = np.dot(centred[:, 0], centred[:, 0]), np.dot(centred[:, 1], centred[:, 1])
    s_rc = np.dot(centred[:, 0], centred[:, 1])
    phi = 0.5 * math.atan2(2.0 * s_rc, s_cc - s_rr)

    # Step 3: points axis_offset px from the centroid at phi, phi + 90 deg, phi - 90 deg, phi + 180 deg.
    thetas = phi + np.array([0.0, np.pi / 2, -np.pi / 2, np.pi])
    axis_refs = centroid + config.axis_offset * np.stack([np.sin(thetas), np.cos(thetas)], axis=1)
    axis_dirs = thetas + np.pi  # reference point -> centroid

    # Step 4: greedy pass over the contour in order. A point is accepted when its direction (point ->
    # centroid) is more than min_direction_gap from every direction accepted so far. Points before the
    # next accepted one are already decided, so the pass only loops over accepted points: after each
    # acceptance, every later point too close to it is struck out at once.
    to_centroid = centroid - contour
    dirs = np.arctan2(to_centroid[:, 0], to_centroid[:, 1])
    alive = (contour[:, 0] != centroid[0]) & (contour[:, 1] != centroid[1])
    alive &= _angle_gap(dirs[:, None], axis_dirs[None, :]).min(axis=1) > config.min_direction_gap
    accepted: list[int] = []
    i = 0
    while i < len(dirs):
        rest = alive[i:]
        j = i + int(np.argmax(rest))
        if not alive[j]:
            break
        accepted.append(j)
        alive &= _angle_gap(dirs, dirs[j]) > config.min_direction_gap
        i = j + 1
    return centroid, np.concatenate([axis_refs, contour[accepted]], axis=0)


def _place_starts(
    contour: np.ndarray, centroid: np.ndarray, refs: np.ndarray, config: SamplerConfig
) -> np.ndarray:
    """Step 5 for all reference points ``[K, 2]`` of one object at once: continuous start pixels
    ``[K, 2]`` (row, col) on the ray centroid -> reference point, start_margin px beyond the farthest
    contour pixel in the push_radius band around that ray."""
    axis = refs - centroid  # [K, 2]
    dist = np.hypot(axis[:, 0], axis[:, 1])
    unit = axis / dist[:, None]  # outward, centroid -> reference point
    rel = contour - centroid  # [N, 2]
    along = rel @ unit.T  # [N, K] signed distance from the centre line (perpendicular through centroid)
    across = rel[:, None, 0] * unit[None, :, 1] - rel[:, None, 1] * unit[None, :, 0]
    in_band = (np.abs(across) <= config.push_radius) & (along > 0)
    extent = np.where(in_band, along, -np.inf).max(axis=0)
    extent = np.maximum(extent, dist)  # no contour in the band: start margin px beyond the point itself
    # The 1e-9 keeps a reference point on the contour (extent == dist up to rounding) from gaining 1 px.
    shift = np.ceil(extent - dist - 1e-9) + config.start_margin
    return refs + unit * shift[:, None]


def _validate(
    start: np.ndarray, ref: np.ndarray, seg: np.ndarray, config: SamplerConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steps 6-7 for all K candidates at once (one vectorised pass per try).

    Args:
        start: ``[K, 2]`` continuous start pixels (row, col) from step 5.
        ref: ``[K, 2]`` reference pixels (row, col) the pushes aim through.
        seg: ``[H, W]`` labels, source of the object-presence map.

    Returns:
        ``(start, end, ok)``: ``[K, 2]`` int start pixels (the first valid of the start and its
        retries), ``[K, 2]`` int end pixels, ``[K]`` bool, False where every try failed (start and end
        are then meaningless).
    """
    height, width = seg.shape
    half = config.crop_size // 2
    b = config.border
    outward = start - ref
    outward /= np.hypot(outward[:, 0], outward[:, 1])[:, None]

    # The reference crops 31x31 around the start, rotates the crop about its centre so that the push
    # points down, and requires its central 15 x 19 window (+-7 along, +-9 across) to be empty. A rotation
    # about the start maps a pixel's offset d to R d, so testing R d against the upright window is the
    # same as testing d's components along and across the push direction, which is done here without
    # resampling an image (hence without the reference's interpolation of the rotated crop). Only crop
    # offsets within the window's circumradius can fall inside it, so only those are read.
    reach = math.hypot(config.check_half_along, config.check_half_across)
    d = np.mgrid[-half : half + 1, -half : half + 1].reshape(2, -1).T  # [M, 2] crop offsets (row, col)
    d = d[np.hypot(d[:, 0], d[:, 1]) <= reach + 1]
    presence = np.pad(presence_map(seg, config), half)  # every crop around an on-image pixel fits
    stride = presence.shape[1]
    flat_presence = presence.ravel()
    flat_d = d[:, 0] * stride + d[:, 1]

    chosen = np.zeros((len(start), 2), dtype=int)
    chosen_dir = np.zeros((len(start), 2))
    ok = np.zeros(len(start), dtype=bool)
    pending = np.arange(len(start))
    for offset in (0.0, *config.retry_offsets):
        trial = np.rint(start[pending] + offset * outward[pending]).astype(int)
        r, c = trial[:, 0], trial[:, 1]
        inside = (r > b) & (r < height - b) & (c > b) & (c < width - b)
        idx, trial = pending[inside], trial[inside]
        push_dir = ref[idx] - trial
        push_dir /= np.hypot(push_dir[:, 0], push_dir[:, 1])[:, None]  # unit (d_row, d_col)
        # Only occupied crop pixels need the window test; they are few next to the M offsets.
        base = (trial[:, 0] + half) * stride + trial[:, 1] + half
        k, m = np.nonzero(flat_presence[base[:, None] + flat_d])
        along = d[m, 0] * push_dir[k, 0] + d[m, 1] * push_dir[k, 1]
        across = d[m, 1] * push_dir[k, 0] - d[m, 0] * push_dir[k, 1]
        hit = (np.abs(along) <= config.check_half_along) & (np.abs(across) <= config.check_half_across)
        blocked = np.zeros(len(idx), dtype=bool)
        blocked[k[hit]] = True
        good = idx[~blocked]
        chosen[good], chosen_dir[good], ok[good] = trial[~blocked], push_dir[~blocked], True
        pending = pending[~ok[pending]]
        if pending.size == 0:
            break
    # Step 7: end = round(start + push_length * unit(start -> reference point)); may leave the image.
    end = np.rint(chosen + config.push_length * chosen_dir).astype(int)
    return chosen, end, ok
