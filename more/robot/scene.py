"""Plan on what the camera saw: the robot stage's execution side and its planning world.

``more.evaluation.episode.run_episode`` drives an execution world and a planning world. On the robot:

* ``PerceivedScene`` is the execution side: its actions go to a ``Robot``; after every action it
  captures a frame and perceives the blocks (``more.robot.perception``); its observation, snapshot
  and "target left the workspace" answers all come from that estimate.
* ``BeliefWorld`` is the planning world: a ``World`` whose scene is only ever an estimate. The
  runner's ``load(case)`` (the layout the operator builds) does not reach it; each new estimate is
  loaded with ``believe``, so the search starts from the perceived poses after every action.

When a ``truth`` callable is given (the simulated reality's ``hidden_truth``), every perception is
scored against it into ``rows`` (perception.csv); the planner never sees it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from more.robot.base import Robot
from more.robot.perception import Detection, PerceptionConfig, to_case, yaw_error
from more.robot.sim_real import TrueObject
from more.world.blocks import BlockShape
from more.world.cases import Case
from more.world.footprints import centroid, iou, parts_at
from more.world.frame import Frame
from more.world.heightmap import PlacedBlock
from more.world.motions import ActionOutcome
from more.world.observation import Observation
from more.world.push_rule import push_fault
from more.world.workspace import WORKSPACE, Workspace
from more.world.world import Snapshot, World

PERCEPTION_COLUMNS = ["case", "trial", "seed", "step", "object", "shape_true", "shape_est", "position_error_mm",
                      "yaw_error_deg", "fit", "detected", "on_table", "iou", "height_error_mm", "centroid_error_mm"]
"""``perception.csv``: one row per true object (or unmatched detection) per perception. ``step`` counts
perceptions of the trial (0: the initial one); ``object`` is the true object's index in the case file
(-1: a detection matching nothing); errors are NaN when unmatched (and the yaw of a round block or of
a reconstruction, whose frame is its own); ``detected`` / ``on_table``: how many blocks perception
found / truly were on the table; ``iou``: the perceived footprint (its shape at its pose) against the
true one; ``height_error_mm``: of the perceived prism's height; ``centroid_error_mm``: between the two
footprints' area centroids (a reconstruction's origin is its centroid, a library block's its bbox centre)."""

MATCH_RADIUS = 0.03
"""A detection matches a true block of its colour at most this far away, metres."""


@dataclass(frozen=True)
class TrueShapes:
    """``perception=truth``: plan on the true objects, geometry and pose, read from the simulated
    reality's hidden truth instead of the frame: the upper bound of what any perception can give."""

    def detect(self, truth: Sequence[TrueObject]) -> list[Detection]:
        return [Detection(t.shape, tuple(t.rgb), t.x, t.y, t.yaw, 1.0, t.geometry) for t in truth]


class BeliefWorld(World):
    """The robot stage's planning world (module docstring): ``load`` forgets, ``believe`` loads."""

    def load(self, case: Case, shapes: Sequence[BlockShape] | None = None) -> int:
        """Ignore the true layout: the belief comes from perception only."""
        return 0

    def believe(self, estimate: Case) -> int:
        """Load a perceived scene (settled like any case)."""
        return World.load(self, estimate)


@dataclass
class PerceivedScene:
    """The execution side of a robot episode (module docstring), shaped like the ``World`` that
    ``run_episode`` drives.

    Attributes:
        robot: executes the actions and takes the frames.
        belief: the planning world; it holds the latest estimate.
        perception: how frames become objects: ``PerceptionConfig`` (the block library),
            ``ReconstructionConfig`` (``more.robot.reconstruct``: prisms from the frame alone) or
            ``TrueShapes`` (the hidden truth: needs ``truth``).
        truth: the hidden true blocks, for scoring ``rows`` only (None: a real robot).
        seed: the trial seed handed to ``robot.reset`` (set before each trial).
        workspace: the workspace; a block whose estimated centre leaves it is off the table.
        rows: this trial's perception rows (``PERCEPTION_COLUMNS`` without case/trial/seed).
    """

    robot: Robot
    belief: BeliefWorld
    perception: PerceptionConfig | TrueShapes | Any = field(default_factory=PerceptionConfig)
    truth: Callable[[], list[TrueObject]] | None = None
    seed: int = 0
    workspace: Workspace = WORKSPACE
    rows: list[dict] = field(default_factory=list)

    def __post_init__(self) -> None:
        if isinstance(self.perception, TrueShapes) and self.truth is None:
            raise ValueError("perception=truth plans on the hidden truth: only robot=sim_real has one")
        self._detections: list[Detection] = []
        self._frame: Frame | None = None
        self._stale = True
        self._step = 0
        self._name = ""

    # --- what run_episode reads -------------------------------------------------------------------
    target_index = 0  # to_case puts the target first

    def load(self, case: Case) -> int:
        """Have ``case`` laid out, then perceive it; returns 0 (no simulation steps here)."""
        self.robot.reset(case, self.seed)
        self.rows, self._step, self._name = [], 0, case.name
        self._perceive()  # no target seen: outside() says so, and the episode ends unsolved (target_unseen)
        return 0

    def observe(self) -> Observation:
        """The belief's observation (the estimate as loaded in the planning world)."""
        self._sync()
        return self.belief.observe()

    def snapshot(self) -> Snapshot:
        self._sync()
        return self.belief.snapshot()

    def placed_blocks(self) -> list[PlacedBlock]:
        """The believed blocks at their estimated poses (what the recording's 3-D view shows)."""
        self._sync()
        return self.belief.placed_blocks()

    def true_blocks(self) -> list[PlacedBlock]:
        """The simulated reality's true blocks (for the recording's side-by-side view; [] on a robot)."""
        hidden = getattr(self.robot, "hidden_blocks", None)
        return hidden() if hidden is not None else []

    @property
    def last_frame(self) -> Frame | None:
        """The camera frame of the latest perception (None before the first)."""
        return self._frame

    def outside(self) -> tuple[int, ...]:
        """``(0,)`` when the target is no longer seen on the table, else ``()``."""
        return () if self._target_seen() else (self.target_index,)

    def push(self, start_xy: Sequence[float], end_xy: Sequence[float]) -> ActionOutcome:
        before = self.outside()
        result = self.robot.push((float(start_xy[0]), float(start_xy[1])), (float(end_xy[0]), float(end_xy[1])))
        self._perceive()
        after = self.outside()
        fault = push_fault(result.executed, result.reason, before, after, self.target_index)
        return ActionOutcome(result.executed, result.reason, outside=after, fault=fault)

    def grasp(self, xy: Sequence[float], angle: float, surface_z: float) -> ActionOutcome:
        """``World.grasp``'s arguments (closing axis (sin angle, cos angle), surface height) as a robot
        grasp; success = something held and the target gone from the table."""
        z = max(float(surface_z) - self.belief.config.grasp_depth, self.robot.envelope.z[0])
        held = self.robot.grasp((float(xy[0]), float(xy[1]), z), math.pi / 2 - float(angle))
        self._perceive()
        success = held and not self._target_seen()
        return ActionOutcome(True, success=success, held=(self.target_index,) if success else (),
                             outside=() if success else self.outside())

    # --- perception -------------------------------------------------------------------------------
    def _perceive(self) -> None:
        self._frame = self.robot.observe()
        truth = self.truth() if self.truth is not None else None
        if isinstance(self.perception, TrueShapes):
            self._detections = self.perception.detect(truth)
        else:
            self._detections = self.perception.detect(self._frame, self.workspace)
        self._stale = True
        if truth is not None:
            self.rows += score(self._detections, truth, self._step)
        self._step += 1

    def _target_seen(self) -> bool:
        return any(d.is_target and bool(self.workspace.contains_xy((d.x, d.y))) for d in self._detections)

    def _sync(self) -> None:
        if self._stale and self._detections and self._target_seen():
            self.belief.believe(to_case(self._detections, self._name))
        self._stale = False


def score(detections: Sequence[Detection], truth: Sequence[TrueObject], step: int) -> list[dict]:
    """Perception rows of one frame: true blocks matched to detections of their colour, nearest
    first within ``MATCH_RADIUS``; unmatched ones on either side get NaN errors."""
    pairs = sorted((math.hypot(d.x - t.x, d.y - t.y), i, j) for i, t in enumerate(truth)
                   for j, d in enumerate(detections) if tuple(d.rgb) == tuple(t.rgb))
    match: dict[int, int] = {}
    used: set[int] = set()
    for dist, i, j in pairs:
        if dist <= MATCH_RADIUS and i not in match and j not in used:
            match[i] = j
            used.add(j)
    common = dict(step=step, detected=len(detections), on_table=len(truth))
    rows = []
    nan = dict(iou=math.nan, height_error_mm=math.nan, centroid_error_mm=math.nan)
    for i, t in enumerate(truth):
        d = detections[match[i]] if i in match else None
        rows.append(dict(object=t.index, shape_true=t.shape, shape_est=d.shape if d else "",
                         position_error_mm=1000 * math.hypot(d.x - t.x, d.y - t.y) if d else math.nan,
                         yaw_error_deg=math.degrees(yaw_error(t.shape, d.yaw, t.yaw))
                         if d and d.block is None else math.nan,
                         fit=d.fit if d else math.nan, **common, **(geometry_errors(d, t) if d else nan)))
    for j, d in enumerate(detections):
        if j not in used:
            rows.append(dict(object=-1, shape_true="", shape_est=d.shape, position_error_mm=math.nan,
                             yaw_error_deg=math.nan, fit=d.fit, **common, **nan))
    return rows


def geometry_errors(d: Detection, t: TrueObject) -> dict[str, float]:
    """How the perceived prism ``d`` (its shape at its pose) differs from the true object ``t``: footprint
    IoU, height error (mm), centroid error (mm); NaN without the true geometry (a hand-made truth)."""
    if t.geometry is None:
        return dict(iou=math.nan, height_error_mm=math.nan, centroid_error_mm=math.nan)
    seen, true = parts_at(d.geometry, d.x, d.y, d.yaw), parts_at(t.geometry, t.x, t.y, t.yaw)
    return dict(iou=iou(seen, true), height_error_mm=1000 * abs(d.geometry.height - t.geometry.height),
                centroid_error_mm=1000 * float(np.linalg.norm(centroid(seen) - centroid(true))))


def perception_summary(rows: Sequence[dict]) -> dict[str, float]:
    """Medians and rates over perception rows: position (mm) and yaw (deg) error of matched blocks,
    shape accuracy, missed and spurious detections per frame."""
    matched = [r for r in rows if r["object"] >= 0 and not math.isnan(r["position_error_mm"])]
    truths = [r for r in rows if r["object"] >= 0]
    yaws = [r["yaw_error_deg"] for r in matched if not math.isnan(r["yaw_error_deg"])]

    def median(key: str) -> float:
        values = [r[key] for r in matched if not math.isnan(r.get(key, math.nan))]
        return float(np.median(values)) if values else math.nan

    frames = {(r.get("case"), r.get("trial"), r["step"]) for r in rows}
    return dict(
        frames=len(frames),
        position_error_mm_median=float(np.median([r["position_error_mm"] for r in matched])) if matched else math.nan,
        position_error_mm_p90=float(np.percentile([r["position_error_mm"] for r in matched], 90)) if matched
        else math.nan,
        yaw_error_deg_median=float(np.median(yaws)) if yaws else math.nan,
        yaw_error_deg_p90=float(np.percentile(yaws, 90)) if yaws else math.nan,
        shape_accuracy=float(np.mean([r["shape_est"] == r["shape_true"] for r in matched])) if matched else math.nan,
        missed_per_frame=(len(truths) - len(matched)) / max(len(frames), 1),
        spurious_per_frame=sum(r["object"] < 0 for r in rows) / max(len(frames), 1),
        iou_median=median("iou"),
        height_error_mm_median=median("height_error_mm"),
        centroid_error_mm_median=median("centroid_error_mm"),
    )


__all__ = ["PerceivedScene", "BeliefWorld", "TrueShapes", "score", "geometry_errors", "perception_summary",
           "PERCEPTION_COLUMNS"]
