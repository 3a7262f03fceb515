"""The 3-D view of a recording: the ``world/...`` entities of ``more.viz.recorder``'s entity tree.

Blocks as prism meshes at their poses, the table and the workspace outline, push and grasp paths in
world metres, and a robot camera frame as a pinhole with its image. The geometry comes from
``more.viz.scene3d``; :class:`Recorder3D` only logs it.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from more.viz.drawing import GRASP_COLORS, PUSH_COLOR
from more.viz.scene3d import grasp_path, pad_boxes, prism_mesh, push_path, table_box, workspace_outline

if TYPE_CHECKING:
    from more.world.frame import Frame
    from more.world.heightmap import PlacedBlock
    from more.world.workspace import Workspace

TRUTH_OFFSET = (0.0, 0.55, 0.0)
"""Where ``world/truth`` (the true blocks, the robot stage's simulated reality) is drawn from ``world``:
a workspace's width and a gap along +y, so both tables are seen side by side."""
PUSH_ARROW_Z = 0.07
"""Metres above the table a push's 3-D arrow is drawn: above the tallest block (0.045 m), so it shows."""


class Recorder3D:
    """The 3-D methods of ``more.viz.Recorder``, which mixes them in: they log through its stream
    (``rec``, the ``rerun`` module ``_rr``, the time set by ``_at``, images by ``_color_image``) and
    keep the meshes already logged in ``_meshes`` (entity -> (shape, colour)).

    On the robot stage the true blocks of the simulated reality (``log_true_blocks``) stand beside
    the believed ones, ``TRUTH_OFFSET`` along +y: what the planner believed next to what was there."""

    rec: Any
    _rr: Any
    _meshes: dict[str, tuple[Any, tuple[int, int, int]]]

    if TYPE_CHECKING:
        def _at(self, timeline: str, step: int, extra_times: Mapping[str, int] | None) -> None: ...

        def _color_image(self, color: np.ndarray, jpeg_quality: int | None) -> Any: ...

    def log_blocks(self, blocks: Sequence[PlacedBlock], step: int, timeline: str = "episode", path: str = "world",
                   *, workspace: Workspace | None = None, clear_actions: bool = True,
                   extra_times: Mapping[str, int] | None = None) -> None:
        """The blocks at their poses in the 3-D view: each label's prism mesh once, static, in its
        object frame (again only if the label's shape or colour changes, e.g. the next case in the same
        file), and its pose at ``step`` as the entity's transform. The first call also logs, static,
        the world's axes (z up), the table slab and the workspace outline. ``clear_actions`` clears
        ``path/actions`` at this step (log the state before the action taken from it)."""
        rr = self._rr
        if not any(e.startswith(f"{path}/blocks/") for e in self._meshes):
            from more.world.workspace import WORKSPACE  # noqa: PLC0415 -- the default workspace

            ws = workspace or WORKSPACE
            centre, half = table_box(ws)
            if path == "world":
                self.rec.log(path, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            self.rec.log(f"{path}/table", rr.Boxes3D(centers=[centre], half_sizes=[half], colors=[(150, 150, 150)],
                                                     fill_mode="solid"), static=True)
            self.rec.log(f"{path}/workspace", rr.LineStrips3D([workspace_outline(ws)], colors=[(60, 60, 60)],
                                                              radii=0.001), static=True)
        for b in blocks:
            key = (b.shape, tuple(int(c) for c in b.rgb))  # the geometry: a reconstruction changes it
            entity = f"{path}/blocks/{int(b.label)}"
            if self._meshes.get(entity) != key:
                vertices, triangles = prism_mesh(b.shape)
                self.rec.log(entity, rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                                               albedo_factor=(*key[1], 255)), static=True)
                self._meshes[entity] = key
        self._at(timeline, step, extra_times)
        for b in blocks:
            self.rec.log(f"{path}/blocks/{int(b.label)}",
                         rr.Transform3D(translation=np.asarray(b.position, float), mat3x3=np.asarray(b.rotation)))
        if clear_actions:
            self.rec.log(f"{path}/actions", rr.Clear(recursive=True))

    def log_true_blocks(self, blocks: Sequence[PlacedBlock], step: int, timeline: str = "episode", *,
                        workspace: Workspace | None = None) -> None:
        """The true blocks (``more.robot.scene.PerceivedScene.true_blocks``) at ``world/truth``, drawn
        ``TRUTH_OFFSET`` beside the believed ones, with their own table."""
        if not any(e.startswith("world/truth/") for e in self._meshes):
            self.rec.log("world/truth", self._rr.Transform3D(translation=TRUTH_OFFSET), static=True)
        self.log_blocks(blocks, step, timeline, "world/truth", workspace=workspace, clear_actions=False)

    def log_push_path(self, start_xy: Sequence[float], end_xy: Sequence[float], z: float, step: int,
                      timeline: str = "episode", path: str = "world/actions/push", color: Sequence[int] = PUSH_COLOR,
                      *, extra_times: Mapping[str, int] | None = None) -> None:
        """A push in the 3-D view from ``start_xy`` to ``end_xy`` (metres, world): an arrow drawn at
        ``PUSH_ARROW_Z``, above the blocks (at the pads' height ``z`` the blocks hide it), and the pads'
        own path as a thin line at ``z`` under ``<path>/pads``."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        start, end = np.asarray(start_xy), np.asarray(end_xy)
        origin, vector = push_path(start, end, max(z, PUSH_ARROW_Z))
        self.rec.log(path, rr.Arrows3D(origins=[origin], vectors=[vector], colors=[tuple(color)], radii=0.003))
        pads, along = push_path(start, end, z)
        self.rec.log(f"{path}/pads", rr.LineStrips3D([[pads, pads + along]], colors=[tuple(color)], radii=0.001))

    def log_grasp_path(self, xy: Sequence[float], angle_rad: float, bottom_z: float, top_z: float, step: int,
                       success: bool | None = None, timeline: str = "episode", path: str = "world/actions/grasp",
                       *, extra_times: Mapping[str, int] | None = None) -> None:
        """A top-down grasp in the 3-D view: the tip's path down to ``bottom_z`` and up to ``top_z``
        (metres, world) and the two open pads at the bottom, across the closing axis of image-plane
        angle ``angle_rad`` (``World.grasp``); coloured as ``log_grasp``."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        color = GRASP_COLORS[None if success is None else bool(success)]
        self.rec.log(path, rr.LineStrips3D([grasp_path(xy, bottom_z, top_z)], colors=[color], radii=0.002))
        centres, half, yaw = pad_boxes(xy, angle_rad, bottom_z)
        turn = rr.RotationAxisAngle(axis=(0.0, 0.0, 1.0), radians=float(yaw))
        self.rec.log(f"{path}/pads", rr.Boxes3D(centers=centres, half_sizes=half, rotations=[turn, turn],
                                                colors=[color], fill_mode="solid"))

    def log_camera(self, frame: Frame, step: int, timeline: str = "episode", path: str = "world/camera", *,
                   image_plane_m: float = 0.1, extra_times: Mapping[str, int] | None = None) -> None:
        """A robot camera frame in the 3-D view: the camera at its (calibrated) pose
        ``frame.world_from_camera`` as a pinhole of ``frame.intrinsics`` (x right, y down, z forward)
        with the colour image on its image plane, drawn ``image_plane_m`` metres in front of it."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        pose, k = np.asarray(frame.world_from_camera, float), frame.intrinsics
        self.rec.log(path, rr.Transform3D(translation=pose[:3, 3], mat3x3=pose[:3, :3]))
        self.rec.log(path, rr.Pinhole(image_from_camera=k.K, resolution=(k.width, k.height),
                                      camera_xyz=rr.ViewCoordinates.RDF, image_plane_distance=image_plane_m))
        self.rec.log(f"{path}/image", self._color_image(np.asarray(frame.rgb), 90))


__all__ = ["PUSH_ARROW_Z", "Recorder3D"]
