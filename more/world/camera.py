"""The pinhole RGB-D camera: intrinsics, pose, its OpenGL matrices, and the reference's cameras
(docs/REFERENCE.md §4). Rendering it and fusing its frames into a heightmap is ``more.world.render``.

Frames and units (metres, radians, pixels):

* **World**: z up, table top at z = 0 (``more.world.world``).
* **Camera frame** (OpenCV): origin at the optical centre, x right in the image, y down in the image,
  z forward along the optical axis. ``Camera.rotation`` is the world-from-camera rotation matrix: its
  columns are the camera x, y, z axes expressed in the world. A world point is
  ``p_world = R @ p_cam + position``.
* **Pixels**: ``u`` = column (0 .. width-1), ``v`` = row (0 .. height-1), row 0 at the top of the image;
  integer ``(u, v)`` is the point a pixel samples (its centre). The pinhole model is ``u = fx X / Z + cx``,
  ``v = fy Y / Z + cy`` and back-projection ``X = (u - cx) Z / fx``, ``Y = (v - cy) Z / fy`` (§4 step 4).
* **Depth** is Z, the distance along the optical axis (not along the ray), metres.

Mapping the intrinsics to PyBullet. PyBullet's ``computeProjectionMatrixFOV`` only takes a vertical
field of view ``2 atan((H/2)/fy)`` and an aspect ratio ``W/H``, i.e. a symmetric frustum with
``fx = fy`` and the principal point at the image centre; it cannot express the RealSense's
off-centre ``cx, cy`` or ``fx != fy``. ``Camera.projection_matrix`` therefore builds the OpenGL
projection matrix itself. OpenGL eye coordinates are ``(xe, ye, ze) = (X, -Y, -Z)`` (x right, y up,
looking down -z). The TinyRenderer samples output pixel ``(u, v)`` at window coordinates
``(x_w, y_w) = (u, H - 1 - v)``, i.e. at a pixel corner, rows flipped by PyBullet (measured by sweeping
a cube's edges in 0.05 px steps), where ``x_ndc = 2 x_w / W - 1`` and ``y_ndc = 2 y_w / H - 1``.
Asking that sample to be the pinhole point ``(u, v)`` gives ``x_ndc = 2 u / W - 1`` and
``y_ndc = 1 - 2 (v + 1) / H``, hence (row-major, acting on column vectors ``(xe, ye, ze, 1)``)::

    [ 2 fx / W        0         1 - 2 cx / W              0          ]
    [    0        2 fy / H    2 (cy + 1) / H - 1          0          ]
    [    0            0       -(f + n) / (f - n)     -2 f n / (f - n)  ]
    [    0            0               -1                    0          ]

with ``n, f`` the near and far planes. With ``fx = fy``, ``cx = W/2`` and ``cy = H/2 - 1`` it is
PyBullet's FOV matrix (which PyBullet computes in float32: its depth rows differ by 1e-5 relative
for the oracle's near/far). A rendered edge then lands on the pixel the pinhole model predicts.
The depth rows are OpenGL's standard ones, so the z-buffer value ``zb`` in [0, 1] converts to
metric depth as ``d = 2 n f / (f + n - (2 zb - 1)(f - n))`` (§4 step 3, ``render.zbuffer_to_depth``).
The view matrix is the eye-from-world transform ``diag(1, -1, -1) [R^T | -R^T position]``. PyBullet
takes both matrices as 16 floats in column-major (OpenGL) order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

LOOKING_DOWN = (0.0, math.pi, -math.pi / 2)
"""The reference's camera orientation, Euler (roll, pitch, yaw), radians, PyBullet fixed-axis XYZ:
optical axis straight down, image x (columns) along world +y, image y (rows) along world +x, so image
rows follow world x like the heightmap's."""

Matrix3 = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]


def euler_to_matrix(euler: tuple[float, float, float]) -> np.ndarray:
    """3x3 rotation of Euler (roll, pitch, yaw), radians, PyBullet's fixed-axis convention
    (about world X, then Y, then Z): ``R = Rz(yaw) Ry(pitch) Rx(roll)``."""
    r, q, y = (float(a) for a in euler)
    cr, sr, cq, sq, cy, sy = math.cos(r), math.sin(r), math.cos(q), math.sin(q), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cq, 0, sq], [0, 1, 0], [-sq, 0, cq]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of an image (pixel convention in the module docstring), shared by the
    simulated cameras and the robot's frames and calibration."""

    width: int
    """Image width: number of columns ``u``, pixels."""
    height: int
    """Image height: number of rows ``v``, pixels."""
    fx: float
    """Focal length along ``u``, pixels."""
    fy: float
    """Focal length along ``v``, pixels."""
    cx: float
    """Principal point's column, pixels (pixel-centre convention)."""
    cy: float
    """Principal point's row, pixels (pixel-centre convention)."""

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size {self.width}x{self.height} must be positive")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths fx={self.fx}, fy={self.fy} must be positive")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        for name in ("fx", "fy", "cx", "cy"):
            object.__setattr__(self, name, float(getattr(self, name)))

    @property
    def K(self) -> np.ndarray:  # noqa: N802 - the usual name of the intrinsics matrix
        """``[3, 3]`` intrinsics ``[[fx, 0, cx], [0, fy, cy], [0, 0, 1]]``."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @property
    def fov_y(self) -> float:
        """Vertical field of view ``2 atan((H/2)/fy)``, radians (§4 step 1)."""
        return 2.0 * math.atan(self.height / 2.0 / self.fy)

    @property
    def aspect(self) -> float:
        """``W / H``."""
        return self.width / self.height


@dataclass(frozen=True)
class Camera:
    """A pinhole RGB-D camera (frames and pixel convention in the module docstring): the image's
    intrinsics, where the camera is, what it clips and how noisy its images are."""

    intrinsics: Intrinsics
    """Image size, focal lengths and principal point, pixels."""
    position: tuple[float, float, float]
    """Optical centre, metres, world frame."""
    rotation: Matrix3 = field(default=((0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0)))  # LOOKING_DOWN
    """World-from-camera rotation matrix (rows of a 3x3), camera frame x right, y down, z forward;
    default ``LOOKING_DOWN``. Build from Euler angles with ``Camera.from_euler``."""
    near: float = 0.01
    """Near clipping plane, metres along the optical axis."""
    far: float = 10.0
    """Far clipping plane, metres along the optical axis."""
    rgb_std: float = 0.0
    """Standard deviation of additive Gaussian colour noise, 0-255 units."""
    depth_std: float = 0.0
    """Standard deviation of additive Gaussian depth noise, metres."""

    def __post_init__(self) -> None:
        if not 0 < self.near < self.far:
            raise ValueError(f"need 0 < near < far, got near={self.near}, far={self.far}")
        if self.rgb_std < 0 or self.depth_std < 0:
            raise ValueError("noise standard deviations must be >= 0")
        rot = np.asarray(self.rotation, dtype=float)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) \
                or np.linalg.det(rot) < 0:
            raise ValueError(f"rotation must be a 3x3 proper rotation matrix, got {self.rotation!r}")
        for name in ("near", "far", "rgb_std", "depth_std"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "position", tuple(float(v) for v in self.position))
        object.__setattr__(self, "rotation", tuple(tuple(float(v) for v in row) for row in rot))

    @classmethod
    def from_euler(cls, intrinsics: Intrinsics, position: tuple[float, float, float],
                   euler: tuple[float, float, float] = LOOKING_DOWN, **kw) -> Camera:
        """A camera whose world-from-camera rotation is Euler (roll, pitch, yaw), radians, PyBullet
        fixed-axis XYZ (the reference's ``orientation``); ``kw``: near, far, rgb_std, depth_std."""
        rot = euler_to_matrix(euler)
        return cls(intrinsics, position, tuple(map(tuple, rot)), **kw)  # type: ignore[arg-type]

    @classmethod
    def from_pose(cls, intrinsics: Intrinsics, world_from_camera: np.ndarray, **kw) -> Camera:
        """A camera at the ``[4, 4]`` world-from-camera transform (metres; a robot frame's
        extrinsics); ``kw``: near, far, rgb_std, depth_std."""
        m = np.asarray(world_from_camera, float)
        return cls(intrinsics, tuple(m[:3, 3]), tuple(map(tuple, m[:3, :3])), **kw)  # type: ignore[arg-type]

    # --- geometry ---------------------------------------------------------------------------------
    @property
    def R(self) -> np.ndarray:  # noqa: N802 - the usual name of a rotation matrix
        """``[3, 3]`` world-from-camera rotation."""
        return np.array(self.rotation, dtype=float)

    @property
    def t(self) -> np.ndarray:
        """``[3]`` optical centre, metres, world."""
        return np.array(self.position, dtype=float)

    @property
    def world_from_camera(self) -> np.ndarray:
        """``[4, 4]`` world-from-camera transform (``R``, ``t``), metres: what ``from_pose`` takes."""
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = self.R, self.t
        return out

    @property
    def has_noise(self) -> bool:
        return self.rgb_std > 0 or self.depth_std > 0

    def without_noise(self) -> Camera:
        """The same camera with both noise terms zero."""
        return replace(self, rgb_std=0.0, depth_std=0.0)

    def view_matrix(self) -> np.ndarray:
        """``[4, 4]`` OpenGL view (eye-from-world) matrix, row-major."""
        eye_from_cam = np.diag([1.0, -1.0, -1.0])
        rot = eye_from_cam @ self.R.T
        out = np.eye(4)
        out[:3, :3] = rot
        out[:3, 3] = -rot @ self.t
        return out

    def projection_matrix(self) -> np.ndarray:
        """``[4, 4]`` OpenGL projection matrix from fx, fy, cx, cy, near, far (see the module docstring),
        row-major."""
        k = self.intrinsics
        w, h, n, f = k.width, k.height, self.near, self.far
        out = np.zeros((4, 4))
        out[0, 0] = 2.0 * k.fx / w
        out[0, 2] = 1.0 - 2.0 * k.cx / w
        out[1, 1] = 2.0 * k.fy / h
        out[1, 2] = 2.0 * (k.cy + 1.0) / h - 1.0
        out[2, 2] = -(f + n) / (f - n)
        out[2, 3] = -2.0 * f * n / (f - n)
        out[3, 2] = -1.0
        return out

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World points ``[..., 3]`` metres -> (u, v, depth): continuous pixel coordinates (pixel-centre
        convention) and depth along the optical axis, metres."""
        cam = (np.asarray(points, dtype=float) - self.t) @ self.R
        z, k = cam[..., 2], self.intrinsics
        return k.fx * cam[..., 0] / z + k.cx, k.fy * cam[..., 1] / z + k.cy, z

    def back_project(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixel coordinates and depth (metres along the axis) -> world points ``[..., 3]`` (§4 step 4)."""
        z, k = np.asarray(depth, dtype=float), self.intrinsics
        x = (np.asarray(u, dtype=float) - k.cx) * z / k.fx
        y = (np.asarray(v, dtype=float) - k.cy) * z / k.fy
        return np.stack([x, y, z], axis=-1) @ self.R.T + self.t


ORACLE = Camera.from_euler(Intrinsics(640, 480, 63e4, 63e4, 320.0, 240.0), (0.5, 0.0, 1000.0), LOOKING_DOWN,
                           near=999.7, far=1001.0)
"""The reference's oracle camera (§4): 1000 m above the workspace centre, looking down, fx = fy = 63e4,
so the view is near-orthographic with about 1.59 mm per pixel at the table (finer than the 2 mm cell);
the 640x480 image covers x 0.5 +- 0.38 m (rows) and y +- 0.51 m (columns). No noise."""

ORACLE_FAST = Camera.from_euler(Intrinsics(288, 288, 63e4, 63e4, 144.0, 144.0), (0.5, 0.0, 1000.0), LOOKING_DOWN,
                                near=999.7, far=1001.0)
"""The oracle cropped to the workspace: same pose and focal length (1.59 mm per pixel, at least one
pixel in every 2 mm cell), 288x288 pixels covering x 0.2714..0.7270 m and y -0.2286..0.2270 m (the
workspace: x 0.276..0.724, y +-0.224). Its principal point (144, 144) makes pixel (u, v) sample exactly where
``ORACLE``'s pixel (u + 176, v + 96) does, so the heightmap is the oracle's (identical on the paper
cases tried) from 3.7x fewer pixels."""

REALSENSE_D455 = Camera.from_euler(Intrinsics(1280, 720, 634.72, 634.118, 644.216, 368.458), (0.5, 0.0, 0.7),
                                   LOOKING_DOWN, near=0.01, far=2.0, rgb_std=3.0, depth_std=0.003)
"""The reference's RealSense-D455-like agent camera (§4): 0.7 m above the workspace centre, looking
down, 1280x720, about 1.1 mm per pixel at the table, RGB noise N(0, 3), depth noise N(0, 0.003 m)."""


__all__ = ["Camera", "Intrinsics", "ORACLE", "ORACLE_FAST", "REALSENSE_D455", "LOOKING_DOWN", "euler_to_matrix"]
