"""Rerun recordings of episodes and searches: one :class:`Recorder` writes one ``.rrd`` file.

Open a file with ``rerun FILE.rrd`` (``.venv/bin/rerun``); check it with ``rerun rrd verify FILE.rrd``.

Entity tree (defaults; every method takes its own ``path``)::

    episode/obs/color            JPEG colour image                    (log_observation)
    episode/obs/height           DepthImage, metres (meter=1.0), viridis over HEIGHT_RANGE
    episode/obs/seg              SegmentationImage of Observation.seg  (AnnotationContext at episode/obs)
    episode/obs/target           SegmentationImage of the target mask only
    episode/obs/actions/push     Arrows2D                               (log_push)
    episode/obs/actions/grasp    LineStrips2D of the two pad footprints  (log_grasp)
    episode/scalars/<name>       Scalars                                (log_scalars)
    world                        ViewCoordinates (z up), static         (log_blocks: the 3-D view)
    world/table, world/workspace the table slab and the workspace outline, static
    world/blocks/<label>         Mesh3D of the block's prism (static, object frame) + Transform3D pose
    world/actions/push           Arrows3D above the blocks, /pads the pads' path (log_push_path)
    world/actions/grasp{,/pads}  LineStrips3D tip path + Boxes3D pads     (log_grasp_path)
    world/camera{,/image}        Transform3D + Pinhole + Image of a robot frame (log_camera)
    search/tree/{links,nodes}    node-link diagram of a search tree     (log_tree_nodes)
    search/state/{color,actions} the tree's root state and its expanded actions

Timelines: every method takes an explicit ``step`` and a ``timeline`` (``"episode"`` or ``"search"``);
the recorder clears the thread's time before each call, so a row carries exactly the timelines it is
given (``extra_times={"episode": k}`` adds more, e.g. to see a search step on the episode timeline).

Pixels: images are indexed ``[row, col]`` (row = world x, col = world y, see ``more.world.workspace``).
Rerun's 2D space has x = right = column and y = down = row, so a pixel point ``(row, col)`` is drawn at
``(x, y) = (col, row)``. Points are drawn as given (no half-pixel shift), which matches the workspace
convention that a pixel's world point is its cell corner.

Recording off: :class:`NullRecorder` has the same methods and does nothing (no rerun import, no file),
so callers never branch; :func:`make_recorder` picks one from an optional path. ``recorder.enabled``
is there for callers that would otherwise build costly arguments.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Self

import numpy as np

from more.viz.blueprint import default_blueprint
from more.viz.drawing import (
    GRASP_COLORS,
    GRASP_OPENING_PX,
    PAD_WIDTH_PX,
    PUSH_COLOR,
    TARGET_COLOR,
    grasp_strips,
    label_color,
    rc_to_xy,
)
from more.viz.scene3d import grasp_path, pad_boxes, prism_mesh, push_path, table_box, workspace_outline
from more.viz.telemetry import import_rerun
from more.viz.tree_layout import draw_tree, layout_tree

if TYPE_CHECKING:
    from more.robot.base import Frame
    from more.world.heightmap import PlacedBlock
    from more.world.observation import Observation
    from more.world.workspace import Workspace

HEIGHT_RANGE = (0.0, 0.06)
"""Metres above the table the height images' colormap spans: the table to just above a block (0.045 m)."""
PUSH_ARROW_Z = 0.07
"""Metres above the table a push's 3-D arrow is drawn: above the tallest block (0.045 m), so it shows."""


class _ClosesOnExit:
    """Context-manager protocol shared by both recorders: ``with`` closes."""

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    def close(self) -> None:
        raise NotImplementedError


class NullRecorder(_ClosesOnExit):
    """Recording off: every method of :class:`Recorder`, doing nothing (no rerun import, no file).

    Accepts and ignores the recorder's constructor arguments, so the two are interchangeable.
    """

    enabled = False
    path: Path | None = None

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        pass

    def close(self) -> None:
        pass

    def flush(self) -> None:
        pass

    def _ignore(self, *args: Any, **kwargs: Any) -> None:
        """Takes whatever the ``Recorder`` method of the same name takes, and does nothing."""

    log_observation = log_push = log_grasp = log_scalars = log_text = log_tree_nodes = clear = _ignore
    log_blocks = log_push_path = log_grasp_path = log_camera = _ignore


class Recorder(_ClosesOnExit):
    """One ``rr.RecordingStream`` streaming to one ``.rrd`` file.

    Args:
        path: the ``.rrd`` file (parent folders are created; an existing file is replaced).
        application_id: rerun application id (recordings of one id share blueprints in the viewer).
        blueprint: True = :func:`default_blueprint`, False/None = none, or a ``rrb.Blueprint``;
            stored in the file as its default blueprint.
        recording_id: optional rerun recording id (e.g. the case name and seed), else random.
        live: also stream to a running viewer at this gRPC URL (``rerun+http://127.0.0.1:9876/proxy``,
            ``more.viz.view.live_url``) as the rows are logged; the file is written all the same.

    Use as a context manager or call :meth:`close`, which flushes and writes the file's footer.
    Log the observation of a step before the action chosen from it: ``log_observation`` clears the
    previous step's actions (``clear_actions=True``).
    """

    enabled = True

    def __init__(
        self,
        path: str | os.PathLike[str],
        application_id: str = "more",
        blueprint: Any = True,
        recording_id: str | None = None,
        live: str | None = None,
    ) -> None:
        rr = import_rerun()
        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if blueprint is True:
            blueprint = default_blueprint()
        elif blueprint is False:
            blueprint = None
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        if live:  # a file sink and a viewer's gRPC sink, both getting every row
            self.rec.set_sinks(rr.FileSink(str(self.path)), rr.GrpcSink(live), default_blueprint=blueprint)
        else:
            self.rec.save(self.path, default_blueprint=blueprint)
        self._closed = False
        self._meshes: dict[int, tuple[str, tuple[int, int, int]]] = {}  # label -> (shape, colour) logged

    # --- lifecycle ------------------------------------------------------------------------------------
    def flush(self) -> None:
        """Push buffered rows to the file (it stays open)."""
        if not self._closed:
            self.rec.flush()

    def close(self) -> None:
        """Flush and close the file (writes the footer); idempotent."""
        if self._closed:
            return
        self._closed = True
        self.rec.flush()
        self.rec.disconnect()

    def _at(self, timeline: str, step: int, extra_times: Mapping[str, int] | None) -> None:
        if self._closed:
            raise RuntimeError(f"recorder for {self.path} is closed")
        self.rec.reset_time()
        self.rec.set_time(timeline, sequence=int(step))
        for name, value in (extra_times or {}).items():
            self.rec.set_time(name, sequence=int(value))

    # --- episode --------------------------------------------------------------------------------------
    def log_observation(
        self,
        obs: Observation,
        step: int,
        timeline: str = "episode",
        path: str = "episode/obs",
        *,
        jpeg_quality: int | None = 90,
        clear_actions: bool = True,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """Log ``obs`` under ``path``: ``color`` (JPEG, or raw when ``jpeg_quality`` is None),
        ``height`` (DepthImage, metres), ``seg`` and ``target`` (SegmentationImages; the annotation
        context at ``path`` paints the target red, the other labels distinct colours, 0 transparent).
        ``clear_actions`` clears ``path/actions`` at this step so the last step's action disappears."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        seg = np.asarray(obs.seg)
        if seg.size and (seg.min() < 0 or seg.max() > np.iinfo(np.uint16).max):
            raise ValueError("segmentation labels must lie in [0, 65535]")
        seg16 = seg.astype(np.uint16)
        target = int(obs.target_label)
        labels = sorted(set(np.unique(seg16).tolist()) | {target})
        infos = [rr.AnnotationInfo(id=0, label="none", color=(0, 0, 0, 0))]
        for label in labels:
            if label == 0:
                continue
            if label == target:
                infos.append(rr.AnnotationInfo(id=label, label=f"target ({label})", color=TARGET_COLOR))
            else:
                infos.append(rr.AnnotationInfo(id=label, label=f"object {label}", color=label_color(label)))
        self.rec.log(path, rr.AnnotationContext(infos))
        self.rec.log(f"{path}/color", self._color_image(np.asarray(obs.color), jpeg_quality))
        height = np.asarray(obs.height, dtype=np.float32)
        self.rec.log(f"{path}/height", rr.DepthImage(height, meter=1.0, colormap="viridis", depth_range=HEIGHT_RANGE,
                                                     draw_order=0.0))
        self.rec.log(f"{path}/seg", rr.SegmentationImage(seg16, opacity=1.0, draw_order=1.0))
        target_img = np.where(seg16 == target, np.uint16(target), np.uint16(0)).astype(np.uint16)
        self.rec.log(f"{path}/target", rr.SegmentationImage(target_img, opacity=0.45, draw_order=2.0))
        if clear_actions:
            self.rec.log(f"{path}/actions", rr.Clear(recursive=True))

    def _color_image(self, color: np.ndarray, jpeg_quality: int | None) -> Any:
        rr = self._rr
        if jpeg_quality is not None and color.dtype == np.uint8 and color.ndim == 3 and color.shape[2] == 3:
            import cv2

            ok, buf = cv2.imencode(
                ".jpg", np.ascontiguousarray(color[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)]
            )
            if ok:
                return rr.EncodedImage(contents=buf.tobytes(), media_type="image/jpeg", draw_order=0.0)
        return rr.Image(color, draw_order=0.0)

    def log_push(
        self,
        start_rc: Sequence[float],
        end_rc: Sequence[float],
        step: int,
        timeline: str = "episode",
        path: str = "episode/obs/actions/push",
        color: Sequence[int] = PUSH_COLOR,
        *,
        label: str | None = None,
        radius: float = 1.5,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """An arrow from pixel ``start_rc`` to ``end_rc`` (both (row, col)) in image space."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        start, end = rc_to_xy(start_rc), rc_to_xy(end_rc)
        self.rec.log(
            path,
            rr.Arrows2D(
                origins=[start],
                vectors=[end - start],
                colors=[tuple(color)],
                radii=radius,
                labels=None if label is None else [label],
                draw_order=10.0,
            ),
        )

    def log_grasp(
        self,
        center_rc: Sequence[float],
        angle_rad: float,
        step: int,
        success: bool | None = None,
        timeline: str = "episode",
        path: str = "episode/obs/actions/grasp",
        *,
        opening_px: float = GRASP_OPENING_PX,
        pad_width_px: float = PAD_WIDTH_PX,
        label: str | None = None,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """The two pad footprints and the jaw line of a top-down grasp at pixel ``center_rc``; the
        closing axis has image-plane angle ``angle_rad`` = atan2(d_row, d_col). Green = success,
        red = failure, yellow = not executed / unknown (``success`` None)."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        color = GRASP_COLORS[None if success is None else bool(success)]
        strips = grasp_strips(center_rc, angle_rad, opening_px, pad_width_px)
        self.rec.log(path, rr.LineStrips2D(strips, colors=[color], radii=1.0, draw_order=10.0))
        if label is None:
            label = {True: "grasp ok", False: "grasp failed", None: "grasp"}[
                None if success is None else bool(success)
            ]
        self.rec.log(
            path,
            rr.Points2D([rc_to_xy(center_rc)], colors=[color], radii=2.0, labels=[label], draw_order=11.0),
        )

    def log_scalars(
        self,
        step: int,
        timeline: str = "episode",
        path: str | None = None,
        extra_times: Mapping[str, int] | None = None,
        **values: float | int | bool | None,
    ) -> None:
        """Each keyword as a scalar series under ``<path>/<name>``; ``path`` defaults to
        ``"<timeline>/scalars"`` (``episode/scalars/q``, ``episode/scalars/plan_s``...). None values
        are skipped."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        root = f"{timeline}/scalars" if path is None else path
        for name, value in values.items():
            if value is None:
                continue
            self.rec.log(f"{root}/{name}", rr.Scalars(float(value)))

    def log_text(
        self,
        path: str,
        text: str,
        step: int,
        timeline: str = "episode",
        *,
        markdown: bool = False,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """A text document at ``path`` (the default layout shows ``episode/text/**`` and
        ``search/text/**``)."""
        rr = self._rr
        self._at(timeline, step, extra_times)
        media = rr.MediaType.MARKDOWN if markdown else rr.MediaType.TEXT
        self.rec.log(path, rr.TextDocument(str(text), media_type=media))

    def clear(
        self,
        path: str,
        step: int,
        timeline: str = "episode",
        *,
        recursive: bool = True,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """Clear ``path`` (and its children when ``recursive``) from ``step`` on."""
        self._at(timeline, step, extra_times)
        self.rec.log(path, self._rr.Clear(recursive=recursive))

    # --- 3-D ------------------------------------------------------------------------------------------
    def log_blocks(
        self,
        blocks: Sequence[PlacedBlock],
        step: int,
        timeline: str = "episode",
        path: str = "world",
        *,
        workspace: Workspace | None = None,
        clear_actions: bool = True,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """The blocks at their poses in the 3-D view: each label's prism mesh once, static, in its
        object frame (again only if the label's shape or colour changes, e.g. the next case in the same
        file), and its pose at ``step`` as the entity's transform. The first call also logs, static,
        the world's axes (z up), the table slab and the workspace outline. ``clear_actions`` clears
        ``path/actions`` at this step (log the state before the action taken from it)."""
        rr = self._rr
        if not self._meshes:
            from more.world.workspace import WORKSPACE  # noqa: PLC0415 -- the default workspace

            ws = workspace or WORKSPACE
            centre, half = table_box(ws)
            self.rec.log(path, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            self.rec.log(f"{path}/table", rr.Boxes3D(centers=[centre], half_sizes=[half], colors=[(150, 150, 150)],
                                                     fill_mode="solid"), static=True)
            self.rec.log(f"{path}/workspace", rr.LineStrips3D([workspace_outline(ws)], colors=[(60, 60, 60)],
                                                              radii=0.001), static=True)
        for b in blocks:
            key = (b.shape.name, tuple(int(c) for c in b.rgb))
            entity = f"{path}/blocks/{int(b.label)}"
            if self._meshes.get(int(b.label)) != key:
                vertices, triangles = prism_mesh(b.shape)
                self.rec.log(entity, rr.Mesh3D(vertex_positions=vertices, triangle_indices=triangles,
                                               albedo_factor=(*key[1], 255)), static=True)
                self._meshes[int(b.label)] = key
        self._at(timeline, step, extra_times)
        for b in blocks:
            self.rec.log(f"{path}/blocks/{int(b.label)}",
                         rr.Transform3D(translation=np.asarray(b.position, float), mat3x3=np.asarray(b.rotation)))
        if clear_actions:
            self.rec.log(f"{path}/actions", rr.Clear(recursive=True))

    def log_push_path(
        self,
        start_xy: Sequence[float],
        end_xy: Sequence[float],
        z: float,
        step: int,
        timeline: str = "episode",
        path: str = "world/actions/push",
        color: Sequence[int] = PUSH_COLOR,
        *,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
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

    def log_grasp_path(
        self,
        xy: Sequence[float],
        angle_rad: float,
        bottom_z: float,
        top_z: float,
        step: int,
        success: bool | None = None,
        timeline: str = "episode",
        path: str = "world/actions/grasp",
        *,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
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

    def log_camera(
        self,
        frame: Frame,
        step: int,
        timeline: str = "episode",
        path: str = "world/camera",
        *,
        image_plane_m: float = 0.1,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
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

    # --- search ---------------------------------------------------------------------------------------
    def log_tree_nodes(
        self,
        step: int,
        nodes: Iterable[Any],
        timeline: str = "search",
        path: str = "search",
        *,
        state: Observation | np.ndarray | None = None,
        actions: str = "root",
        show_labels: bool | None = None,
        extra_times: Mapping[str, int] | None = None,
    ) -> None:
        """Draw a search tree (a full snapshot; each call replaces the previous one).

        ``nodes``: :class:`TreeNode`, dicts or objects with ``id, parent, depth, visits, value, reward,
        action, chosen`` (see :class:`TreeNode`). Under ``<path>/tree``: ``links`` (LineStrips2D, one
        per parent link, chosen links thick orange) and ``nodes`` (Points2D at x = depth, y = leaf order
        via :func:`layout_tree`; roots white, chosen orange, others blue; labels ``id N= Q=``; radius
        grows with visits). Under ``<path>/state``: ``color`` = ``state`` (an Observation or an RGB
        image, when given) and ``actions`` = the nodes' push actions as arrows (``actions="root"``: the
        roots' children only, which start from that state; ``"all"``: every node with an action),
        alpha by visit share, the chosen one orange.
        """
        if actions not in ("root", "all"):
            raise ValueError(f"actions must be 'root' or 'all', not {actions!r}")
        self._at(timeline, step, extra_times)
        image = None if state is None else self._color_image(np.asarray(getattr(state, "color", state)), 90)
        draw_tree(self._rr, self.rec, layout_tree(nodes), path, image, actions, show_labels)


def make_recorder(path: str | os.PathLike[str] | None, **kwargs: Any) -> Recorder | NullRecorder:
    """A :class:`Recorder` writing ``path``, or a :class:`NullRecorder` when ``path`` is None/empty."""
    if not path:
        return NullRecorder()
    return Recorder(path, **kwargs)
