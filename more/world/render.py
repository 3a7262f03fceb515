"""Rendering a ``Camera`` with PyBullet and fusing its frames into a heightmap (docs/REFERENCE.md §4).

This is the slow, faithful path next to ``World.observe`` (which rasterises the known block
geometry): PyBullet's software TinyRenderer draws the scene, the z-buffer becomes metric depth, the
pixels are back-projected to a world point cloud and binned into the workspace grid with the highest
point winning each cell, exactly as the reference builds every heightmap. The camera model, its
frames and the matrices handed to PyBullet are ``more.world.camera``'s.

Cost, measured on 2 shared CPU cores over 20 paper cases (4-11 blocks), median: ``ORACLE`` (640x480)
renders in 58 ms and ``observe_camera`` takes 83 ms; ``ORACLE_FAST`` (the same pixels cropped to the
workspace, 288x288) 18 ms and 25 ms; ``REALSENSE_D455`` (1280x720) 186 ms and 327 ms with noise;
``World.observe`` rasterises in 0.7 ms. Under load from other processes these double.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from more.world.bullet import p
from more.world.camera import ORACLE, Camera
from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace

if TYPE_CHECKING:
    from more.world.world import World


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
    w, h = camera.intrinsics.width, camera.intrinsics.height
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
    k = camera.intrinsics
    v, u = np.mgrid[0:k.height, 0:k.width].astype(np.float64)
    cam = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones_like(u)], axis=-1)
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


__all__ = ["RGBD", "zbuffer_to_depth", "render", "pointcloud", "heightmap_from_rgbd", "observe_camera"]
