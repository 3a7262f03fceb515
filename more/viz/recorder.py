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
    world/truth/blocks/<label>   the robot stage's true blocks beside the believed ones (log_true_blocks)
    world/actions/push           Arrows3D above the blocks, /pads the pads' path (log_push_path)
    world/actions/grasp{,/pads}  LineStrips3D tip path + Boxes3D pads     (log_grasp_path)
    world/camera{,/image}        Transform3D + Pinhole + Image of a robot frame (log_camera)
    search/tree/{links,nodes}    node-link diagram of a search tree     (log_tree_nodes)
    search/state/{color,actions} the tree's root state and its expanded actions

The ``world/...`` methods are ``more.viz.recorder3d.Recorder3D``'s, which :class:`Recorder` mixes in.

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
from more.viz.recorder3d import Recorder3D
from more.viz.telemetry import import_rerun
from more.viz.tree_layout import draw_tree, layout_tree

if TYPE_CHECKING:
    from more.world.observation import Observation

HEIGHT_RANGE = (0.0, 0.06)
"""Metres above the table the height images' colormap spans: the table to just above a block (0.045 m)."""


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
    log_blocks = log_true_blocks = log_push_path = log_grasp_path = log_camera = _ignore


class Recorder(Recorder3D, _ClosesOnExit):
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
        self._meshes: dict[str, tuple[Any, tuple[int, int, int]]] = {}  # entity -> (shape, colour) logged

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
