"""Rotations as UR poses write them: rotation vectors (unit axis times angle) to and from matrices."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np


def rotation_vector(rotation: np.ndarray) -> np.ndarray:
    """Rotation matrix ``[3, 3]`` -> rotation vector (unit axis * angle, angle in [0, pi]), as UR poses use."""
    r = np.asarray(rotation, dtype=float)
    skew = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])  # 2 sin(angle) * axis
    sin2, cos = float(np.linalg.norm(skew)), float(np.clip((np.trace(r) - 1.0) / 2.0, -1.0, 1.0))
    angle = math.atan2(sin2 / 2.0, cos)  # atan2, not acos: exact for small angles too
    if sin2 == 0.0 and cos > 0:
        return np.zeros(3)
    if angle < math.pi / 2:
        return skew / sin2 * angle
    # towards pi the skew part vanishes; the symmetric part cos I + (1 - cos) a a^T stays exact
    aat = ((r + r.T) / 2.0 - cos * np.eye(3)) / (1.0 - cos)
    k = int(np.argmax(np.diag(aat)))
    axis = aat[:, k] / math.sqrt(aat[k, k])
    return (-axis if axis @ skew < 0 else axis) / np.linalg.norm(axis) * angle


def rotation_matrix(rotvec: Sequence[float]) -> np.ndarray:
    """Rotation vector -> ``[3, 3]`` rotation matrix (Rodrigues)."""
    v = np.asarray(rotvec, dtype=float)
    angle = float(np.linalg.norm(v))
    x, y, z = v / angle if angle > 1e-15 else (0.0, 0.0, 0.0)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + math.sin(angle) * k + (1 - math.cos(angle)) * k @ k
