"""Rerun recordings of episodes and searches: one :class:`Recorder` writes one ``.rrd`` file.

Open a file with ``rerun FILE.rrd`` (``.venv/bin/rerun``); check it with ``rerun rrd verify FILE.rrd``.

Entity tree (defaults; every method takes its own ``path``)::

    episode/obs/color            JPEG colour image                    (log_observation)
    episode/obs/height           DepthImage, metres (meter=1.0)
    episode/obs/seg              SegmentationImage of Observation.seg  (AnnotationContext at episode/obs)
    episode/obs/target           SegmentationImage of the target mask only
    episode/obs/actions/push     Arrows2D                               (log_push)
    episode/obs/actions/grasp    LineStrips2D of the two pad footprints  (log_grasp)
    episode/scalars/<name>       Scalars                                (log_scalars)
    search/tree/{links,nodes}    node-link diagram of a search tree     (log_tree_nodes)
    search/state/{color,actions} the tree's root state and its expanded actions

Timelines: every method takes an explicit ``step`` and a ``timeline`` (``"episode"`` or ``"search"``);
the recorder clears the thread's time before each call, so a row carries exactly the timelines it is
given (``extra_times={"episode": k}`` adds more, e.g. to see a search step on the episode timeline).

Pixels: images are indexed ``[row, col]`` (row = world x, col = world y, see ``more.sim.workspace``).
Rerun's 2D space has x = right = column and y = down = row, so a pixel point ``(row, col)`` is drawn at
``(x, y) = (col, row)``. Points are drawn as given (no half-pixel shift), which matches the workspace
convention that a pixel's world point is its cell corner.

Telemetry: rerun's usage analytics (PostHog events, sent to ``tel.rerun.io``) are collected by the
``rerun`` executable (viewer and CLI: every command, ``rrd verify`` included, records a
``cli_command_invoked`` event and writes ``~/.config/rerun/analytics.json`` plus a session file under
``~/.local/share/rerun/analytics/``). Rerun 0.41 has no ``RERUN_ANALYTICS`` variable: its pipeline
(``re_analytics``) is off when the config says ``analytics_enabled: false`` (``rerun analytics disable``,
a per-user file outside the project) or when the environment variable ``CI`` is set to any value,
unless ``FORCE_RERUN_ANALYTICS`` is truthy. The Python SDK writing to a file sends nothing (checked: no
config or session file appears). :func:`disable_rerun_analytics` therefore sets ``CI=1`` (setdefault),
removes ``FORCE_RERUN_ANALYTICS``, and sets ``TELEMETRY_ENABLED=false`` (rerun's own performance-tracing
switch; off the OTLP export path too) in ``os.environ``, so that every ``rerun`` process started from
here inherits it. The recorder calls it before importing rerun; use :func:`rerun_cli_env` for the
environment of a ``subprocess`` running the CLI.

Recording off: :class:`NullRecorder` has the same methods and does nothing (no rerun import, no file),
so callers never branch; :func:`make_recorder` picks one from an optional path. ``recorder.enabled``
is there for callers that would otherwise build costly arguments.
"""

from __future__ import annotations

import colorsys
import math
import os
import shutil
import sys
from collections.abc import Iterable, Mapping, MutableMapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any, Self

import numpy as np

if TYPE_CHECKING:
    from more.sim.observation import Observation

# --- telemetry ---------------------------------------------------------------------------------------

_NO_TELEMETRY_ENV = {
    "CI": "1",  # re_analytics: any value of CI turns the analytics pipeline off
    "TELEMETRY_ENABLED": "false",  # re_perf_telemetry: no tracing subscribers / OTLP export
}


def disable_rerun_analytics(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Make rerun (SDK and every ``rerun`` executable started with ``env``) send no usage data.

    Sets ``CI=1`` and ``TELEMETRY_ENABLED=false`` unless already set and drops
    ``FORCE_RERUN_ANALYTICS`` (which would override ``CI``). ``env`` defaults to ``os.environ``
    (so child processes inherit it); returns ``env``. See the module docstring for the evidence.
    """
    env = os.environ if env is None else env
    for key, value in _NO_TELEMETRY_ENV.items():
        env.setdefault(key, value)
    env.pop("FORCE_RERUN_ANALYTICS", None)
    return env


def rerun_cli_env() -> dict[str, str]:
    """A copy of ``os.environ`` with rerun's analytics off, for ``subprocess.run(..., env=...)``."""
    return dict(disable_rerun_analytics(dict(os.environ)))


def rerun_executable() -> Path:
    """The ``rerun`` CLI of this interpreter's environment (next to ``sys.executable``), else PATH's."""
    here = Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    if here.exists():
        return here
    found = shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("no rerun executable next to sys.executable nor on PATH")
    return Path(found)


def _import_rerun() -> Any:
    disable_rerun_analytics()
    import rerun

    return rerun


# --- drawing constants ---------------------------------------------------------------------------------

GRASP_OPENING_PX = 48.0
"""Pad-centre gap of the open gripper, pixels (0.096 m at 2 mm/px, ``more.sim.gripper.PAD_GAP_OPEN``)."""
PAD_WIDTH_PX = 11.0
"""Pad extent across the jaw (perpendicular to the closing axis), pixels (0.022 m)."""
PAD_DEPTH_PX = 7.5
"""Pad extent along the closing axis, pixels (0.015 m)."""

TARGET_COLOR = (255, 40, 40)
PUSH_COLOR = (0, 200, 255)
GRASP_COLORS = {True: (40, 220, 60), False: (255, 60, 60), None: (255, 210, 0)}
CHOSEN_COLOR = (255, 150, 0)
NODE_COLOR = (90, 140, 200)
ROOT_COLOR = (240, 240, 240)


def label_color(label: int) -> tuple[int, int, int]:
    """A stable, distinct RGB for a non-target object label (golden-ratio hues, reds avoided)."""
    hue = 0.12 + (0.618034 * label) % 0.76  # stay clear of red, which marks the target
    r, g, b = colorsys.hsv_to_rgb(hue, 0.65, 0.95)
    return (round(255 * r), round(255 * g), round(255 * b))


def rc_to_xy(rc: Sequence[float] | np.ndarray) -> np.ndarray:
    """Pixel ``(row, col)`` ``[..., 2]`` -> rerun 2D ``(x, y) = (col, row)``, float32."""
    rc = np.asarray(rc, dtype=np.float32)
    return rc[..., ::-1].copy()


def grasp_strips(
    center_rc: Sequence[float],
    angle_rad: float,
    opening_px: float = GRASP_OPENING_PX,
    pad_width_px: float = PAD_WIDTH_PX,
    pad_depth_px: float = PAD_DEPTH_PX,
) -> list[np.ndarray]:
    """Rerun-space polylines of a grasp: two closed pad rectangles and the jaw line between them.

    ``angle_rad`` is the image-plane angle ``atan2(d_row, d_col)`` of the closing axis
    (``more.sim.workspace.image_angle``); pads sit at ``center ± opening/2`` along it.
    """
    cx, cy = float(center_rc[1]), float(center_rc[0])
    axis = np.array([math.cos(angle_rad), math.sin(angle_rad)])  # (x=col, y=row) of (d_col, d_row)
    across = np.array([-axis[1], axis[0]])
    center = np.array([cx, cy])
    strips = []
    for sign in (-1.0, 1.0):
        pad_c = center + sign * (opening_px / 2) * axis
        a, b = (pad_depth_px / 2) * axis, (pad_width_px / 2) * across
        corners = [pad_c - a - b, pad_c + a - b, pad_c + a + b, pad_c - a + b, pad_c - a - b]
        strips.append(np.array(corners, dtype=np.float32))
    jaw = np.array([center - (opening_px / 2) * axis, center + (opening_px / 2) * axis], dtype=np.float32)
    strips.append(jaw)
    return strips


# --- search trees --------------------------------------------------------------------------------------


@dataclass
class TreeNode:
    """One search-tree node as :meth:`Recorder.log_tree_nodes` reads it (a dict with these keys or any
    object with these attributes works as well; missing fields take these defaults).

    Attributes:
        id: unique, hashable.
        parent: the parent's id; None (or an id not in the list) for a root.
        depth: tree depth; None = computed from the parent links (root 0).
        visits: visit count N.
        value: value estimate Q (drawn as given).
        reward: immediate reward of the action into this node, or None.
        action: ``(start_rc, end_rc)`` push in pixels (row, col) that led here, or None.
        chosen: on the chosen path (highlighted).
        prior: the search prior of that action (MORE's PPN value), or None (not drawn).
    """

    id: Any
    parent: Any = None
    depth: int | None = None
    visits: int = 0
    value: float | None = None
    reward: float | None = None
    action: tuple[Sequence[float], Sequence[float]] | None = None
    chosen: bool = False
    prior: float | None = None


_NODE_FIELDS = ("id", "parent", "depth", "visits", "value", "reward", "action", "chosen", "prior")


def _as_tree_node(node: Any) -> TreeNode:
    if isinstance(node, TreeNode):
        return node
    if isinstance(node, Mapping):
        get = node.get
    else:

        def get(name: str, default: Any = None) -> Any:
            return getattr(node, name, default)

    defaults = TreeNode(id=None)
    values = {f: get(f, getattr(defaults, f)) for f in _NODE_FIELDS}
    if values["id"] is None:
        raise ValueError(f"tree node without an id: {node!r}")
    return TreeNode(**values)


@dataclass(frozen=True)
class TreeLayout:
    """Node-link layout of a forest: ``xy[i]`` is node ``i``'s position (x = depth, y = leaf order),
    ``parent_index[i]`` its parent's index or -1, ``depth[i]`` the structural depth (root 0)."""

    nodes: list[TreeNode]
    xy: np.ndarray
    parent_index: np.ndarray
    depth: np.ndarray


def layout_tree(nodes: Iterable[Any], x_gap: float = 100.0, y_gap: float = 20.0) -> TreeLayout:
    """Lay out a forest: leaves at consecutive rows in depth-first order (children in list order),
    each parent at the mean row of its children, columns by depth (``node.depth`` when given).

    Raises ValueError on duplicate ids. Nodes caught in a parent cycle are placed as extra roots.
    """
    tree = [_as_tree_node(n) for n in nodes]
    index: dict[Any, int] = {}
    for i, n in enumerate(tree):
        if n.id in index:
            raise ValueError(f"duplicate tree node id {n.id!r}")
        index[n.id] = i
    count = len(tree)
    parent = np.full(count, -1, dtype=np.int64)
    children: list[list[int]] = [[] for _ in range(count)]
    roots = []
    for i, n in enumerate(tree):
        p = index.get(n.parent, -1) if n.parent is not None else -1
        if p < 0 or p == i:
            roots.append(i)
        else:
            parent[i] = p
            children[p].append(i)

    row = np.full(count, np.nan)
    depth = np.full(count, -1, dtype=np.int64)
    next_leaf = 0

    def place(root: int) -> None:
        nonlocal next_leaf
        depth[root] = 0
        stack = [(root, False)]
        while stack:
            i, done = stack.pop()
            if done:
                row[i] = float(np.mean(row[children[i]]))
                continue
            if not children[i]:
                row[i] = next_leaf
                next_leaf += 1
                continue
            stack.append((i, True))
            for c in reversed(children[i]):
                depth[c] = depth[i] + 1
                stack.append((c, False))

    for r in roots:
        place(r)
    for i in range(count):  # parent cycles: unreachable from any root; cut the cycle at i
        if depth[i] < 0:
            children[parent[i]].remove(i)
            parent[i] = -1
            place(i)

    col = np.array([n.depth if n.depth is not None else depth[i] for i, n in enumerate(tree)], dtype=float)
    xy = np.stack([col * x_gap, row * y_gap], axis=-1).astype(np.float32) if count else np.zeros((0, 2))
    return TreeLayout(nodes=tree, xy=xy, parent_index=parent, depth=depth)


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{float(value):.3g}"


def _stats(node: TreeNode) -> str:
    """``N= Q=``, plus ``P=`` (the prior) when the node carries one."""
    text = f"N={int(node.visits or 0)} Q={_fmt(node.value)}"
    return text if node.prior is None else f"{text} P={_fmt(node.prior)}"


# --- recorders -----------------------------------------------------------------------------------------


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


class Recorder(_ClosesOnExit):
    """One ``rr.RecordingStream`` streaming to one ``.rrd`` file.

    Args:
        path: the ``.rrd`` file (parent folders are created; an existing file is replaced).
        application_id: rerun application id (recordings of one id share blueprints in the viewer).
        blueprint: True = :func:`default_blueprint`, False/None = none, or a ``rrb.Blueprint``;
            stored in the file as its default blueprint.
        recording_id: optional rerun recording id (e.g. the case name and seed), else random.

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
    ) -> None:
        rr = _import_rerun()
        self._rr = rr
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if blueprint is True:
            blueprint = default_blueprint()
        elif blueprint is False:
            blueprint = None
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.rec.save(self.path, default_blueprint=blueprint)
        self._closed = False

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
        self.rec.log(f"{path}/height", rr.DepthImage(height, meter=1.0, draw_order=0.0))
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
        rr = self._rr
        if actions not in ("root", "all"):
            raise ValueError(f"actions must be 'root' or 'all', not {actions!r}")
        self._at(timeline, step, extra_times)
        lay = layout_tree(nodes)
        tree_path, state_path = f"{path}/tree", f"{path}/state"
        count = len(lay.nodes)
        if count == 0:
            self.rec.log(tree_path, rr.Clear(recursive=True))
            self.rec.log(f"{state_path}/actions", rr.Clear(recursive=True))
            return

        visits = np.array([max(int(n.visits or 0), 0) for n in lay.nodes], dtype=float)
        chosen = np.array([bool(n.chosen) for n in lay.nodes])
        is_root = lay.parent_index < 0
        max_visits = max(visits.max(), 1.0)

        # links
        link_children = np.flatnonzero(~is_root)
        if link_children.size:
            strips = [np.stack([lay.xy[lay.parent_index[c]], lay.xy[c]]) for c in link_children]
            on_path = chosen[link_children] & chosen[lay.parent_index[link_children]]
            self.rec.log(
                f"{tree_path}/links",
                rr.LineStrips2D(
                    strips,
                    colors=[CHOSEN_COLOR if p else (120, 120, 120) for p in on_path],
                    radii=[1.5 if p else 0.5 for p in on_path],
                    draw_order=1.0,
                ),
            )
        else:
            self.rec.log(f"{tree_path}/links", rr.Clear(recursive=False))

        # nodes
        colors = [
            CHOSEN_COLOR if c else (ROOT_COLOR if r else NODE_COLOR)
            for c, r in zip(chosen, is_root, strict=True)
        ]
        radii = 2.0 + 4.0 * np.sqrt(visits / max_visits)
        labels = [f"{n.id} {_stats(n)}" for n in lay.nodes]
        self.rec.log(
            f"{tree_path}/nodes",
            rr.Points2D(
                lay.xy, radii=radii, colors=colors, labels=labels, show_labels=show_labels, draw_order=2.0
            ),
        )

        # state image and its expanded actions
        if state is not None:
            image = np.asarray(getattr(state, "color", state))
            self.rec.log(f"{state_path}/color", self._color_image(image, 90))
        picked = [
            i
            for i, n in enumerate(lay.nodes)
            if n.action is not None and (actions == "all" or (lay.depth[i] == 1))
        ]
        if picked:
            starts = np.stack([rc_to_xy(lay.nodes[i].action[0]) for i in picked])
            ends = np.stack([rc_to_xy(lay.nodes[i].action[1]) for i in picked])
            arrow_colors = []
            for i in picked:
                if chosen[i]:
                    arrow_colors.append((*CHOSEN_COLOR, 255))
                else:
                    alpha = int(70 + 185 * visits[i] / max_visits)
                    arrow_colors.append((*PUSH_COLOR, alpha))
            self.rec.log(
                f"{state_path}/actions",
                rr.Arrows2D(
                    origins=starts,
                    vectors=ends - starts,
                    colors=arrow_colors,
                    radii=[1.5 if chosen[i] else 0.8 for i in picked],
                    labels=[_stats(lay.nodes[i]) for i in picked],
                    show_labels=show_labels,
                    draw_order=10.0,
                ),
            )
        else:
            self.rec.log(f"{state_path}/actions", rr.Clear(recursive=False))


def make_recorder(path: str | os.PathLike[str] | None, **kwargs: Any) -> Recorder | NullRecorder:
    """A :class:`Recorder` writing ``path``, or a :class:`NullRecorder` when ``path`` is None/empty."""
    if not path:
        return NullRecorder()
    return Recorder(path, **kwargs)


# --- blueprint -----------------------------------------------------------------------------------------


def default_blueprint(
    obs_path: str = "episode/obs",
    scalars_path: str = "episode/scalars",
    search_path: str = "search",
) -> Any:
    """The layout a recording opens on: left, the colour image with the target tint and the actions
    (large), segmentation and height below; right, the scalar time series, the search tree / search
    state / each simulated state's heightmap (tabs; the latter on the ``search`` timeline) and the
    text notes. The time panel starts on the ``episode`` timeline."""
    disable_rerun_analytics()
    import rerun.blueprint as rrb

    obs = rrb.Vertical(
        rrb.Spatial2DView(
            name="Colour + actions",
            origin=obs_path,
            contents=["$origin/color", "$origin/target", "$origin/actions/**"],
        ),
        rrb.Horizontal(
            rrb.Spatial2DView(
                name="Segmentation", origin=obs_path, contents=["$origin/seg", "$origin/actions/**"]
            ),
            rrb.Spatial2DView(
                name="Height", origin=obs_path, contents=["$origin/height", "$origin/actions/**"]
            ),
        ),
        row_shares=[3, 2],
    )
    side = rrb.Vertical(
        rrb.TimeSeriesView(name="Scalars", origin=scalars_path),
        rrb.Tabs(
            rrb.Spatial2DView(name="Search tree", origin=f"{search_path}/tree"),
            rrb.Spatial2DView(name="Search state", origin=f"{search_path}/state"),
            rrb.Spatial2DView(name="Simulated states", origin=f"{search_path}/sim",
                              contents=["$origin/height", "$origin/target"]),
        ),
        rrb.TextDocumentView(name="Notes", origin="/", contents=["/episode/text/**", "/search/text/**"]),
        row_shares=[2, 3, 1],
    )
    return rrb.Blueprint(
        rrb.Horizontal(obs, side, column_shares=[3, 2]),
        rrb.TimePanel(timeline="episode"),
        collapse_panels=False,
    )
