"""Rendered RGB-D cameras and the heightmap from their point clouds (docs/REFERENCE.md §4).

This is the slow, faithful path next to ``World.observe`` (which rasterises the known block
geometry): PyBullet's software TinyRenderer draws the scene, the z-buffer becomes metric depth, the
pixels are back-projected to a world point cloud and binned into the workspace grid with the highest
point winning each cell, exactly as the reference builds every heightmap.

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
metric depth as ``d = 2 n f / (f + n - (2 zb - 1)(f - n))`` (§4 step 3). The view matrix is the
eye-from-world transform ``diag(1, -1, -1) [R^T | -R^T position]``. PyBullet takes both matrices as
16 floats in column-major (OpenGL) order.

Cost, measured on 2 shared CPU cores over 20 paper cases (4-11 blocks), median: ``ORACLE`` (640x480)
renders in 58 ms and ``observe_camera`` takes 83 ms; ``ORACLE_FAST`` (the same pixels cropped to the
workspace, 288x288) 18 ms and 25 ms; ``REALSENSE_D455`` (1280x720) 186 ms and 327 ms with noise;
``World.observe`` rasterises in 0.7 ms. Under load from other processes these double.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from more.world.bullet import p
from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace

if TYPE_CHECKING:
    from more.world.world import World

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
class Camera:
    """A pinhole RGB-D camera (frames and pixel convention in the module docstring).

    Attributes:
        width, height: image size, pixels (columns, rows).
        fx, fy: focal lengths, pixels. cx, cy: principal point, pixels (pixel-centre convention).
        position: optical centre, metres, world frame.
        rotation: world-from-camera rotation matrix (rows of a 3x3), camera frame x right, y down,
            z forward; default ``LOOKING_DOWN``. Build from Euler angles with ``Camera.from_euler``.
        near, far: clipping planes, metres along the optical axis.
        rgb_std: standard deviation of additive Gaussian colour noise, 0-255 units.
        depth_std: standard deviation of additive Gaussian depth noise, metres.
    """

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    position: tuple[float, float, float]
    rotation: Matrix3 = field(default=((0.0, 1.0, 0.0), (1.0, 0.0, 0.0), (0.0, 0.0, -1.0)))  # LOOKING_DOWN
    near: float = 0.01
    far: float = 10.0
    rgb_std: float = 0.0
    depth_std: float = 0.0

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ValueError(f"image size {self.width}x{self.height} must be positive")
        if not (self.fx > 0 and self.fy > 0):
            raise ValueError(f"focal lengths fx={self.fx}, fy={self.fy} must be positive")
        if not 0 < self.near < self.far:
            raise ValueError(f"need 0 < near < far, got near={self.near}, far={self.far}")
        if self.rgb_std < 0 or self.depth_std < 0:
            raise ValueError("noise standard deviations must be >= 0")
        rot = np.asarray(self.rotation, dtype=float)
        if rot.shape != (3, 3) or not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) \
                or np.linalg.det(rot) < 0:
            raise ValueError(f"rotation must be a 3x3 proper rotation matrix, got {self.rotation!r}")
        object.__setattr__(self, "width", int(self.width))
        object.__setattr__(self, "height", int(self.height))
        for name in ("fx", "fy", "cx", "cy", "near", "far", "rgb_std", "depth_std"):
            object.__setattr__(self, name, float(getattr(self, name)))
        object.__setattr__(self, "position", tuple(float(v) for v in self.position))
        object.__setattr__(self, "rotation", tuple(tuple(float(v) for v in row) for row in rot))

    @classmethod
    def from_euler(cls, width: int, height: int, fx: float, fy: float, cx: float, cy: float,
                   position: tuple[float, float, float], euler: tuple[float, float, float] = LOOKING_DOWN,
                   **kw) -> Camera:
        """A camera whose world-from-camera rotation is Euler (roll, pitch, yaw), radians, PyBullet
        fixed-axis XYZ (the reference's ``orientation``); ``kw``: near, far, rgb_std, depth_std."""
        rot = euler_to_matrix(euler)
        return cls(width, height, fx, fy, cx, cy, position, tuple(map(tuple, rot)), **kw)  # type: ignore[arg-type]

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
        w, h, n, f = self.width, self.height, self.near, self.far
        out = np.zeros((4, 4))
        out[0, 0] = 2.0 * self.fx / w
        out[0, 2] = 1.0 - 2.0 * self.cx / w
        out[1, 1] = 2.0 * self.fy / h
        out[1, 2] = 2.0 * (self.cy + 1.0) / h - 1.0
        out[2, 2] = -(f + n) / (f - n)
        out[2, 3] = -2.0 * f * n / (f - n)
        out[3, 2] = -1.0
        return out

    def project(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World points ``[..., 3]`` metres -> (u, v, depth): continuous pixel coordinates (pixel-centre
        convention) and depth along the optical axis, metres."""
        cam = (np.asarray(points, dtype=float) - self.t) @ self.R
        z = cam[..., 2]
        return self.fx * cam[..., 0] / z + self.cx, self.fy * cam[..., 1] / z + self.cy, z

    def back_project(self, u: np.ndarray, v: np.ndarray, depth: np.ndarray) -> np.ndarray:
        """Pixel coordinates and depth (metres along the axis) -> world points ``[..., 3]`` (§4 step 4)."""
        z = np.asarray(depth, dtype=float)
        x = (np.asarray(u, dtype=float) - self.cx) * z / self.fx
        y = (np.asarray(v, dtype=float) - self.cy) * z / self.fy
        return np.stack([x, y, z], axis=-1) @ self.R.T + self.t


ORACLE = Camera.from_euler(640, 480, 63e4, 63e4, 320.0, 240.0, (0.5, 0.0, 1000.0), LOOKING_DOWN,
                           near=999.7, far=1001.0)
"""The reference's oracle camera (§4): 1000 m above the workspace centre, looking down, fx = fy = 63e4,
so the view is near-orthographic with about 1.59 mm per pixel at the table (finer than the 2 mm cell);
the 640x480 image covers x 0.5 +- 0.38 m (rows) and y +- 0.51 m (columns). No noise."""

ORACLE_FAST = Camera.from_euler(288, 288, 63e4, 63e4, 144.0, 144.0, (0.5, 0.0, 1000.0), LOOKING_DOWN,
                                near=999.7, far=1001.0)
"""The oracle cropped to the workspace: same pose and focal length (1.59 mm per pixel, at least one
pixel in every 2 mm cell), 288x288 pixels covering x 0.2714..0.7270 m and y -0.2286..0.2270 m (the
workspace: x 0.276..0.724, y +-0.224). Its principal point (144, 144) makes pixel (u, v) sample exactly where
``ORACLE``'s pixel (u + 176, v + 96) does, so the heightmap is the oracle's (identical on the paper
cases tried) from 3.7x fewer pixels."""

REALSENSE_D455 = Camera.from_euler(1280, 720, 634.72, 634.118, 644.216, 368.458, (0.5, 0.0, 0.7),
                                   LOOKING_DOWN, near=0.01, far=2.0, rgb_std=3.0, depth_std=0.003)
"""The reference's RealSense-D455-like agent camera (§4): 0.7 m above the workspace centre, looking
down, 1280x720, about 1.1 mm per pixel at the table, RGB noise N(0, 3), depth noise N(0, 0.003 m)."""


@dataclass(frozen=True)
class RGBD:
    """One rendered frame.

    Attributes:
        rgb: ``[H, W, 3]`` uint8 colour.
        depth: ``[H, W]`` float32 metres along the optical axis (``camera.far`` where nothing is drawn).
        seg: ``[H, W]`` int32 PyBullet body unique id of the visible surface, -1 where nothing is drawn.
        camera: the camera that took it.
    """

    rgb: np.ndarray
    depth: np.ndarray
    seg: np.ndarray
    camera: Camera


def zbuffer_to_depth(zbuffer: np.ndarray, near: float, far: float) -> np.ndarray:
    """OpenGL z-buffer values in [0, 1] -> depth along the optical axis, metres (§4 step 3), float64."""
    zb = np.asarray(zbuffer, dtype=np.float64)
    return 2.0 * near * far / (far + near - (2.0 * zb - 1.0) * (far - near))


def render(client: int, camera: Camera, rng: np.random.Generator | None = None) -> RGBD:
    """Render ``camera``'s view of PyBullet client ``client`` with the TinyRenderer, shadows off.

    Noise (``camera.rgb_std``, ``camera.depth_std``) is added only when ``rng`` is given; colour noise is
    rounded and clipped to 0-255.
    """
    w, h = camera.width, camera.height
    view = camera.view_matrix().T.reshape(-1).tolist()  # column-major, as OpenGL and PyBullet want
    proj = camera.projection_matrix().T.reshape(-1).tolist()
    _, _, rgba, zbuf, seg = p.getCameraImage(w, h, viewMatrix=view, projectionMatrix=proj, shadow=0,
                                             renderer=p.ER_TINY_RENDERER, physicsClientId=client)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[..., :3].copy()
    depth = zbuffer_to_depth(np.asarray(zbuf).reshape(h, w), camera.near, camera.far)
    seg = np.asarray(seg).reshape(h, w).astype(np.int32)
    depth = depth.astype(np.float32)
    if rng is not None and camera.rgb_std > 0:
        noisy = rng.standard_normal(rgb.shape, dtype=np.float32) * np.float32(camera.rgb_std) + rgb
        rgb = np.clip(np.rint(noisy), 0, 255).astype(np.uint8)
    if rng is not None and camera.depth_std > 0:
        depth += rng.standard_normal(depth.shape, dtype=np.float32) * np.float32(camera.depth_std)
    return RGBD(rgb=rgb, depth=depth, seg=seg, camera=camera)


@lru_cache(maxsize=4)
def _rays(camera: Camera) -> np.ndarray:
    """``[H, W, 3]`` read-only world-frame ray of every pixel, scaled to unit optical-axis depth:
    ``R @ ((u - cx) / fx, (v - cy) / fy, 1)``, so a pixel's point is ``position + depth * ray``."""
    v, u = np.mgrid[0:camera.height, 0:camera.width].astype(np.float64)
    cam = np.stack([(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)], axis=-1)
    rays = cam @ camera.R.T
    rays.flags.writeable = False
    return rays


def pointcloud(rgbd: RGBD, keep_background: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Back-project every pixel (§4 step 4): ``X = (u - cx) d / fx``, ``Y = (v - cy) d / fy``, ``Z = d``,
    then ``p_world = R p_cam + position``.

    Returns ``(points, colors, ids)``: ``[N, 3]`` float64 world points, metres; ``[N, 3]`` uint8 colours;
    ``[N]`` int32 body ids, in row-major pixel order. Pixels where nothing was drawn (id -1) are dropped
    unless ``keep_background``.
    """
    cam = rgbd.camera
    rays = _rays(cam)
    if keep_background:
        depth, rays, colors, ids = rgbd.depth.reshape(-1), rays.reshape(-1, 3), rgbd.rgb.reshape(-1, 3), \
            rgbd.seg.reshape(-1)
    else:
        keep = rgbd.seg >= 0
        depth, rays, colors, ids = rgbd.depth[keep], rays[keep], rgbd.rgb[keep], rgbd.seg[keep]
    points = rays * depth.astype(np.float64)[:, None]
    points += cam.t
    return points, colors, ids


def _label_lookup(ids: np.ndarray, body_to_label: Mapping[int, int]) -> np.ndarray:
    """Labels of body ``ids`` (0 for bodies not in the mapping)."""
    if len(ids) == 0:
        return np.zeros(0, np.int32)
    keys = np.fromiter(body_to_label.keys(), dtype=np.int64, count=len(body_to_label))
    vals = np.fromiter(body_to_label.values(), dtype=np.int64, count=len(body_to_label))
    lo = int(min(ids.min(), keys.min(initial=0)))
    hi = int(max(ids.max(), keys.max(initial=0)))
    lut = np.zeros(hi - lo + 1, np.int32)
    lut[keys - lo] = vals
    return lut[ids.astype(np.int64) - lo]


def heightmap_from_rgbd(rgbd: RGBD, workspace: Workspace = WORKSPACE,
                        body_to_label: Mapping[int, int] | None = None, target_label: int = 1,
                        table_ids: Collection[int] = ()) -> Observation:
    """Top-down ``Observation`` from one frame's point cloud (§4 step 5).

    Points inside the workspace box (x, y in the grid, ``z_min <= z <= z_max``) are binned into cells
    with ``Workspace.world_to_pix`` (cell corner convention); in each cell the highest point wins and
    carries its height (``z - workspace.table_z``, metres), colour and label. The label is
    ``body_to_label[id]``, 0 for any other body (the floor, the gripper). Points of ``table_ids`` keep
    their height but are painted black, like the reference's black table. ``World``'s floor lies 0.4 mm
    below ``z_min``, so bare table reads 0 as in ``World.observe`` (the reference's visual table at z = 0
    reads 0.0001); only noisy depth lifts floor points into the box. Empty cells: height 0, black,
    label 0.
    """
    points, colors, ids = pointcloud(rgbd)
    h, w = workspace.shape
    z_lo, z_hi = workspace.bounds[2]
    rc = workspace.world_to_pix(points[:, :2])
    keep = ((rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w)
            & (points[:, 2] >= z_lo) & (points[:, 2] <= z_hi))
    rc, z, colors, ids = rc[keep], points[keep, 2], colors[keep], ids[keep]
    cell = rc[:, 0] * w + rc[:, 1]
    order = np.lexsort((z, cell))  # by cell, then by z ascending: a cell's last point is its highest
    cell_sorted = cell[order]
    last = order[np.r_[cell_sorted[1:] != cell_sorted[:-1], True]] if len(order) else order
    height = np.zeros(h * w, np.float32)
    seg = np.zeros(h * w, np.int32)
    color = np.zeros((h * w, 3), np.uint8)
    height[cell[last]] = z[last] - workspace.table_z
    labels = _label_lookup(ids[last], body_to_label or {})
    seg[cell[last]] = labels
    win_colors = colors[last].copy()
    if table_ids:
        win_colors[np.isin(ids[last], np.fromiter(table_ids, dtype=np.int64))] = 0
    color[cell[last]] = win_colors
    return Observation(color=color.reshape(h, w, 3), height=height.reshape(h, w), seg=seg.reshape(h, w),
                       target_label=target_label)


def observe_camera(world: World, camera: Camera = ORACLE,
                   rng: np.random.Generator | None = None) -> Observation:
    """Heightmap of a ``more.world.world.World`` through a rendered camera instead of rasterising.

    The k-th block (``world.blocks[k].body``) gets label ``k + 1`` and the target label is
    ``world.target_index + 1``, as in ``World.observe``; the floor is the (black) table. The parked
    gripper (``gripper.PARK_POSITION``, 1 m up at the robot base) is outside both reference cameras'
    views (behind the RealSense, outside the oracle's frame and above the workspace box); a gripper over
    the workspace would be seen, with label 0.
    """
    rgbd = render(world.client, camera, rng)
    body_to_label = {b.body: k + 1 for k, b in enumerate(world.blocks)}
    return heightmap_from_rgbd(rgbd, world.workspace, body_to_label, target_label=world.target_index + 1,
                               table_ids=(world.floor,))


__all__ = ["Camera", "RGBD", "ORACLE", "ORACLE_FAST", "REALSENSE_D455", "LOOKING_DOWN", "euler_to_matrix",
           "zbuffer_to_depth", "render", "pointcloud", "heightmap_from_rgbd", "observe_camera"]
