"""The PPN's frame, inputs and training labels (docs/REFERENCE.md §10).

Everything is built in the *push frame*: the 224x224 images are zero-padded to ``PADDED`` = 320 (48
pixels each side, so no corner leaves the frame under any rotation) and rotated counter-clockwise on
screen by the push's image angle theta = atan2(d_row, d_col) about the frame centre, so that the push
points towards +column. A pixel ``(row, col)`` of the original image sits at ``(row + 48, col + 48)``
before the rotation.

Two images describe a state (both ``[224, 224]`` uint8, as stored by ``more.learning.ppn.store``):
``target`` (255 on the target, else 0) and ``objects`` (``Observation.relabelled_mask``: target 255,
other objects 50, 60, ..., background 0). The network input is their pair divided by 255
(docs/REFERENCE.md §10 "Input", channel 0 the target).

Deviations (half a pixel): the rotation centre is the frame's exact centre (159.5, 159.5), not the
reference's OpenCV pixel (160, 160), so a rotation by pi maps the padded image onto itself.

The per-state network (``PPNState``) sees the state in the *world frame* instead (``state_input``)
and is trained on the same labels carried back there (``world_label_maps``: built in the push frame
as §10 says, then rotated back and cropped to 224 x 224); its direction channels are blended by
``direction_blend``. ``symmetry`` applies one of the square's 8 rotations and reflections to a
state's images and pushes alike (its training augmentation).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np

from more.world.observation import Observation

IMAGE = 224
"""Side of the heightmap images (``Workspace.shape``)."""
PADDED = 320
"""Side of the push frame."""
OFFSET = (PADDED - IMAGE) // 2
"""Padding on each side: original pixel (r, c) is padded pixel (r + 48, c + 48)."""
CENTRE = (PADDED - 1) / 2
"""Rotation centre (x = y), pixels of the padded frame."""

PATCH_RADIUS = 1
"""The label patch is (2 r + 1)^2 = 3x3 around the rotated start pixel."""
MAX_WEIGHT = 50.0
"""Centre weight of a label patch: min(N, 50); the 8 neighbours get half."""
COLLISION_WINDOW = (16, 11)
"""(rows, cols) around a pixel in which any object pixel means the finger would land on it."""
COLLISION_WEIGHT = 0.001
THIN_AIR_ROWS = 16
"""Rows of the band checked ahead of a pixel for the thin-air rule."""
THIN_AIR_AHEAD = 55
"""Pixels ahead (+col in the push frame) that the band spans, the pixel itself included as 0."""
THIN_AIR_WEIGHT = 0.0001
READ_WINDOW = 7
"""A push's value is the max of the PPN output over a 7x7 window at its rotated start pixel."""
VALUE_MAX = 1.2
"""eta: values are clipped to [0, 1.2] where they are used as a prior."""


@dataclass(frozen=True)
class PushGeometry:
    """A push in heightmap pixels: start (r0, c0) and end (r1, c1); the end may lie off the image."""

    r0: int
    c0: int
    r1: int
    c1: int

    @property
    def degrees(self) -> float:
        """Rotation that makes the push point to +col: atan2(d_row, d_col) in degrees."""
        return math.degrees(math.atan2(self.r1 - self.r0, self.c1 - self.c0))


def rotation(degrees: float, size: int = PADDED) -> np.ndarray:
    """``[2, 3]`` affine map from the padded frame to the push frame at ``size`` pixels (``size`` <
    ``PADDED`` also scales down, for networks that read a smaller input). Points are (x = col, y = row)
    as OpenCV expects."""
    m = cv2.getRotationMatrix2D((CENTRE, CENTRE), degrees, size / PADDED)
    m[:, 2] += (size - PADDED) / 2  # the centre stays the centre of a smaller frame
    return m


def state_images(obs: Observation) -> tuple[np.ndarray, np.ndarray]:
    """``(target, objects)``: the two ``[224, 224]`` uint8 images of a state (module docstring)."""
    return np.where(obs.target_mask, 255, 0).astype(np.uint8), obs.relabelled_mask()


def pad(image: np.ndarray) -> np.ndarray:
    """``[224, 224]`` -> ``[320, 320]``, zeros around."""
    out = np.zeros((PADDED, PADDED), dtype=image.dtype)
    out[OFFSET:OFFSET + IMAGE, OFFSET:OFFSET + IMAGE] = image
    return out


def to_push_frame(image: np.ndarray, degrees: float, size: int = PADDED) -> np.ndarray:
    """Pad a ``[224, 224]`` image and rotate it into the push frame (nearest neighbour)."""
    return cv2.warpAffine(pad(image), rotation(degrees, size), (size, size), flags=cv2.INTER_NEAREST,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=0)


def start_in_push_frame(push: PushGeometry, size: int = PADDED) -> tuple[float, float]:
    """The push's start pixel ``(row, col)`` in the push frame at ``size`` (not rounded)."""
    m = rotation(push.degrees, size)
    x, y = m @ np.array([push.c0 + OFFSET, push.r0 + OFFSET, 1.0])
    return float(y), float(x)


def ppn_input(target: np.ndarray, objects: np.ndarray, pushes: Sequence[PushGeometry],
              size: int = PADDED) -> np.ndarray:
    """The network input for each push: ``[n, 2, size, size]`` float32, channel 0 the target mask,
    channel 1 the object label image, both / 255, in each push's frame."""
    out = np.empty((len(pushes), 2, size, size), dtype=np.float32)
    for k, push in enumerate(pushes):
        out[k, 0] = to_push_frame(target, push.degrees, size)
        out[k, 1] = to_push_frame(objects, push.degrees, size)
    out *= 1.0 / 255.0
    return out


def label_maps(objects: np.ndarray, push: PushGeometry, label: float, visits: int) -> tuple[np.ndarray, np.ndarray]:
    """Target and weight maps ``[320, 320]`` float32 of one record, in its push frame (§10 "Labels").

    1. The target is ``max(label, 0)`` on the 3x3 patch around the rotated start pixel; the weight is
       min(N, 50) at its centre and half that on the 8 neighbours.
    2. Over the whole image, a pixel with any object pixel in the 16 x 11 window centred on it
       (collision) gets target 0, weight 0.001;
    3. then a pixel with no object pixel in the 16-row band from it to 55 px ahead (thin air) gets
       target 0, weight 0.0001, overriding everything before.
    Every other pixel has weight 0. Window rows run from -8 to +7 around the pixel, the collision
    window's columns from -5 to +5 (OpenCV's kernel anchor at ``size // 2``).
    """
    rot = to_push_frame(objects, push.degrees)
    occupied = (rot > 0).astype(np.uint8)
    target = np.zeros((PADDED, PADDED), np.float32)
    weight = np.zeros((PADDED, PADDED), np.float32)
    r, c = (int(round(v)) for v in start_in_push_frame(push))
    w = float(min(visits, MAX_WEIGHT))
    rs = slice(max(r - PATCH_RADIUS, 0), r + PATCH_RADIUS + 1)
    cs = slice(max(c - PATCH_RADIUS, 0), c + PATCH_RADIUS + 1)
    target[rs, cs] = max(float(label), 0.0)
    weight[rs, cs] = w / 2
    if 0 <= r < PADDED and 0 <= c < PADDED:
        weight[r, c] = w
    rows, cols = COLLISION_WINDOW
    collision = cv2.dilate(occupied, np.ones((rows, cols), np.uint8)) > 0
    ahead = cv2.dilate(occupied, np.ones((THIN_AIR_ROWS, THIN_AIR_AHEAD + 1), np.uint8),
                       anchor=(0, THIN_AIR_ROWS // 2), borderType=cv2.BORDER_CONSTANT, borderValue=0)
    thin_air = ahead == 0
    target[collision] = 0.0
    weight[collision] = COLLISION_WEIGHT
    target[thin_air] = 0.0
    weight[thin_air] = THIN_AIR_WEIGHT
    return target, weight


def state_input(target: np.ndarray, objects: np.ndarray, size: int = IMAGE) -> np.ndarray:
    """``[2, size, size]`` float32: the state's target mask and object label image / 255 in the world
    frame (area-averaged when ``size`` < 224), the input of ``PPNState``."""
    out = np.stack([target, objects]).astype(np.float32)
    if size != IMAGE:
        out = np.stack([cv2.resize(c, (size, size), interpolation=cv2.INTER_AREA) for c in out])
    return out * (1.0 / 255.0)


def world_label_maps(objects: np.ndarray, push: PushGeometry, label: float,
                     visits: int) -> tuple[np.ndarray, np.ndarray]:
    """``label_maps`` carried into the world frame: the push-frame maps rotated back (nearest) and
    cropped to the ``[224, 224]`` heightmap, so that pixel ``(r, c)`` is the label of pushing from
    ``(r, c)`` in this push's direction."""
    target, weight = label_maps(objects, push, label, visits)
    back = cv2.invertAffineTransform(rotation(push.degrees))
    crop = slice(OFFSET, OFFSET + IMAGE)
    return tuple(cv2.warpAffine(m, back, (PADDED, PADDED), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT,
                                borderValue=0)[crop, crop] for m in (target, weight))


def direction_blend(degrees: float, directions: int) -> tuple[int, int, float]:
    """``(k0, k1, a)``: a push in image direction ``degrees`` reads ``(1 - a) channel k0 + a channel
    k1`` of a network whose channel k points at ``360 k / directions`` degrees (k1 = k0 + 1, circular)."""
    u = (degrees % 360.0) / (360.0 / directions)
    k0 = int(np.floor(u)) % directions
    return k0, (k0 + 1) % directions, float(u - np.floor(u))


def symmetry(image: np.ndarray, turns: int, flip: bool) -> np.ndarray:
    """One of the 8 symmetries of the square on a ``[..., 224, 224]`` image: ``flip`` mirrors the
    columns, then ``turns`` quarter turns counter-clockwise on screen (``np.rot90``)."""
    out = image[..., ::-1] if flip else image
    return np.ascontiguousarray(np.rot90(out, turns, axes=(-2, -1)))


def symmetric_push(push: PushGeometry, turns: int, flip: bool) -> PushGeometry:
    """``push`` moved as ``symmetry`` moves the image pixels."""
    n = IMAGE - 1

    def move(r: int, c: int) -> tuple[int, int]:
        if flip:
            c = n - c
        for _ in range(turns % 4):
            r, c = n - c, r
        return r, c

    (r0, c0), (r1, c1) = move(push.r0, push.c0), move(push.r1, push.c1)
    return PushGeometry(r0, c0, r1, c1)


def read_values(output: np.ndarray, pushes: Sequence[PushGeometry]) -> np.ndarray:
    """Each push's value from the network outputs ``[n, 320, 320]`` in the push frames: the max over
    the 7x7 window at its rotated start pixel (unclipped). The reference rotates the output back and
    reads the window at the padded start; reading it in the push frame skips that resampling."""
    half = READ_WINDOW // 2
    values = np.empty(len(pushes), np.float32)
    for k, push in enumerate(pushes):
        r, c = (int(round(v)) for v in start_in_push_frame(push))
        values[k] = output[k, max(r - half, 0):r + half + 1, max(c - half, 0):c + half + 1].max()
    return values
