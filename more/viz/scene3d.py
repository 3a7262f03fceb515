"""Geometry of the 3-D view, without rerun: block prisms as triangle meshes, the table slab, and the
gripper's push and grasp paths, all in metres in the world frame (z up, the table at
``Workspace.table_z``). :class:`more.viz.recorder3d.Recorder3D` logs what these return."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from more.world.workspace import WORKSPACE, Workspace

if TYPE_CHECKING:
    from more.world.blocks import BlockShape


def prism_mesh(shape: BlockShape) -> tuple[np.ndarray, np.ndarray]:
    """``shape`` as a closed triangle mesh in its object frame: vertices ``[V, 3]`` (float32, metres)
    and triangles ``[T, 3]`` (uint32 vertex indices, counter-clockwise seen from outside). Each convex
    part is a prism from -height/2 to +height/2, its caps fanned from the first corner; a part's
    vertices are not shared with the next, so each face gets its own flat shading."""
    vertices, triangles = [], []
    for corners in shape.part_vertices():
        n = len(corners) // 2  # bottom ring then top ring (BlockShape.part_vertices)
        base = sum(len(v) for v in vertices)
        vertices.append(corners)
        for i in range(1, n - 1):
            triangles.append((base, base + i + 1, base + i))  # bottom cap, facing -z
            triangles.append((base + n, base + n + i, base + n + i + 1))  # top cap, facing +z
        for i in range(n):
            j = (i + 1) % n
            triangles.append((base + i, base + j, base + n + j))
            triangles.append((base + i, base + n + j, base + n + i))
    return (np.concatenate(vertices).astype(np.float32), np.asarray(triangles, dtype=np.uint32))


def table_box(workspace: Workspace = WORKSPACE, thickness: float = 0.01) -> tuple[np.ndarray, np.ndarray]:
    """(centre, half size) of a slab under the workspace, its top at the table surface."""
    (x0, x1), (y0, y1), _ = workspace.bounds
    z = workspace.table_z
    return (np.array([(x0 + x1) / 2, (y0 + y1) / 2, z - thickness / 2]),
            np.array([(x1 - x0) / 2, (y1 - y0) / 2, thickness / 2]))


def workspace_outline(workspace: Workspace = WORKSPACE) -> np.ndarray:
    """``[5, 3]`` closed outline of the workspace on the table surface."""
    (x0, x1), (y0, y1), _ = workspace.bounds
    z = workspace.table_z + 1e-4
    return np.array([[x0, y0, z], [x1, y0, z], [x1, y1, z], [x0, y1, z], [x0, y0, z]])


def closing_axis(angle: float) -> np.ndarray:
    """World (x, y) unit vector of a grasp's closing axis for the image-plane angle ``angle``
    (``World.grasp``: the axis is (sin angle, cos angle))."""
    return np.array([math.sin(angle), math.cos(angle)])


def grasp_path(xy: np.ndarray | tuple[float, float], bottom_z: float, top_z: float) -> np.ndarray:
    """``[3, 3]`` the tip's path of a top-down grasp: above the grasp point, down to ``bottom_z``
    (the pads' lower edge, metres), back up to ``top_z``; drawn as one strip."""
    x, y = float(xy[0]), float(xy[1])
    return np.array([[x, y, top_z], [x, y, bottom_z], [x, y, top_z]])


def pad_boxes(xy: np.ndarray | tuple[float, float], angle: float, bottom_z: float,
              gap: float | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """The two pads at the bottom of a grasp, ``gap`` apart (centre to centre; None: open): centres
    ``[2, 3]``, half sizes ``[2, 3]`` (in the pad's frame: x across the closing axis, y along it, z up)
    and the rotation about z (radians) that puts the pad frame's y on the closing axis."""
    from more.world.gripper import PAD_GAP_OPEN, PAD_SIZE  # noqa: PLC0415 -- keeps pybullet out of `import more.viz`

    gap = PAD_GAP_OPEN if gap is None else gap
    axis = closing_axis(angle)
    centre = np.array([float(xy[0]), float(xy[1]), bottom_z + PAD_SIZE[2] / 2])
    offset = np.array([*(axis * gap / 2), 0.0])
    half = np.tile(np.asarray(PAD_SIZE) / 2, (2, 1))
    return np.stack([centre - offset, centre + offset]), half, -angle


def push_path(start_xy: np.ndarray, end_xy: np.ndarray, z: float) -> tuple[np.ndarray, np.ndarray]:
    """(origin, vector) of a push at the pads' height ``z`` (metres, world)."""
    start = np.array([float(start_xy[0]), float(start_xy[1]), z])
    end = np.array([float(end_xy[0]), float(end_xy[1]), z])
    return start, end - start


__all__ = ["closing_axis", "grasp_path", "pad_boxes", "prism_mesh", "push_path", "table_box", "workspace_outline"]
