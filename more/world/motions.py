"""The gripper's actions on a ``World``: straight-line pushes and top-down grasps (docs/REFERENCE.md §5).

Each action places the gripper at its start (the one teleport, refused when a pad would start in a
block), drives it step by step through its constraints, parks it, settles the blocks and checks for
a blow-up, and reports an ``ActionOutcome`` instead of raising, so that planners can prune invalid
pushes. Units: metres and radians, world frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from more.world.bullet import p
from more.world.gripper import PAD_GAP_CLOSED, PAD_GAP_OPEN
from more.world.push_rule import push_fault

if TYPE_CHECKING:
    from more.world.config import SimConfig
    from more.world.gripper import Gripper

BIN = (0.5, 0.6, 0.03)
"""Where a retrieved object is put: off the table, well inside the blow-up radius."""


@dataclass(frozen=True)
class ActionOutcome:
    """Result of one simulated action.

    Attributes:
        valid: False when the action could not be carried out or the simulator blew up; the world is
            then in an undefined state and should be restored.
        reason: why it is invalid (``start_in_collision``, ``blowup``), or ``""``.
        steps: physics steps spent, settling included.
        success: grasps only: the target is lifted and held.
        held: grasps only: indices of the objects that were lifted (the target or others).
        outside: indices of objects whose centre left the workspace square after the action.
        fault: pushes only: the verdict of ``more.world.push_rule.push_fault`` (``""``: a valid push).
    """

    valid: bool
    reason: str = ""
    steps: int = 0
    success: bool = False
    held: tuple[int, ...] = ()
    outside: tuple[int, ...] = ()
    fault: str = ""


class Motions:
    """Push and grasp of ``more.world.world.World``, which mixes them in: they drive its ``gripper``,
    step its physics (``step``, ``settle``) and judge the outcome on its blocks."""

    if TYPE_CHECKING:  # what the world provides, declared here so that motions need not import it
        client: int
        config: SimConfig
        gripper: Gripper
        blocks: list[Any]  # the world's blocks, ``.body`` their PyBullet ids
        target_index: int

        @property
        def bodies(self) -> list[int]: ...

        def step(self, n: int = 1) -> None: ...

        def settle(self, max_steps: int | None = None) -> int: ...

        def positions(self) -> np.ndarray: ...

        def outside(self) -> tuple[int, ...]: ...

        def blown_up(self) -> bool: ...

    def _finish(self, steps: int, **kw) -> ActionOutcome:
        if self.blown_up():
            return ActionOutcome(False, "blowup", steps, **kw)
        return ActionOutcome(True, "", steps, outside=self.outside(), **kw)

    def _move(self, start: np.ndarray, end: np.ndarray, yaw: float, speed: float,
              gap: tuple[float, float] | None = None, pad_force: float | None = None,
              stop_on_force: float | None = None, squeeze: float | None = None) -> int:
        """Drive the tip from ``start`` to ``end`` (metres, world) and the pad gap from ``gap[0]`` to
        ``gap[1]`` (metres; unchanged if None) in a straight line, tip and pads at most ``speed`` m/s,
        constraint force ``pad_force`` (newtons, default ``gripper_force``); with ``squeeze`` (metres)
        the pads are held that far inside their measured gap instead. Stops early when the contact
        force on the pads exceeds ``stop_on_force`` newtons (the force guard). Returns the steps taken."""
        g0, g1 = gap if gap is not None else (self.gripper.gap, self.gripper.gap)
        travel = max(float(np.linalg.norm(end - start)), abs(g1 - g0))
        n = max(1, math.ceil(travel / (speed * self.config.time_step)))
        held = None if squeeze is None else self.gripper.measured_gap() - squeeze
        for k in range(1, n + 1):
            f = k / n
            if held is not None:  # never wider than before: a block that pushes the pads apart is not let go
                held = min(held, self.gripper.measured_gap() - squeeze)
            width = g0 + (g1 - g0) * f if held is None else held
            self.gripper.drive(start + (end - start) * f, yaw, width, pad_force=pad_force)
            self.step()
            if stop_on_force is not None and k % 4 == 0 and self.gripper.contact_force() > stop_on_force:
                return k
        return n

    def _place_gripper(self, tip: np.ndarray, yaw: float, gap: float) -> bool:
        """Teleport the gripper to its start pose (the only teleport of an action); False, with the
        gripper parked again, when a pad would start inside or touching a block."""
        self.gripper.teleport(tip, yaw, gap)
        p.performCollisionDetection(physicsClientId=self.client)
        if self.gripper.touching(self.bodies):
            self.gripper.park()
            return False
        return True

    def push(self, start_xy: np.ndarray | tuple[float, float],
             end_xy: np.ndarray | tuple[float, float]) -> ActionOutcome:
        """Push in a straight line from ``start_xy`` to ``end_xy`` (metres, world) with the closed
        fingers side by side across the push direction, pad bottoms ``push_z`` above the table
        (docs/REFERENCE.md §5); then retract and settle."""
        start = np.array([*start_xy, self.config.push_z], dtype=float)
        end = np.array([*end_xy, self.config.push_z], dtype=float)
        yaw = math.atan2(end[1] - start[1], end[0] - start[0])
        g = self.gripper
        before = self.outside()
        if not self._place_gripper(start, yaw, PAD_GAP_CLOSED):
            return ActionOutcome(False, "start_in_collision", fault="start_in_collision")
        steps = self._move(start, end, yaw, self.config.push_speed)
        self.step(5)  # let the tip catch up with the end of its path
        g.park()
        steps += 5 + self.settle()
        out = self._finish(steps)
        return replace(out, fault=push_fault(out.valid, out.reason, before, out.outside, self.target_index))

    def push_can_start(self, start_xy: np.ndarray | tuple[float, float],
                       end_xy: np.ndarray | tuple[float, float]) -> bool:
        """Whether ``push`` would start: the fingers placed at ``start_xy`` touch no block. Costs
        one collision query, no physics step; the gripper is parked again."""
        start = np.array([*start_xy, self.config.push_z], dtype=float)
        yaw = math.atan2(end_xy[1] - start[1], end_xy[0] - start[0])
        ok = self._place_gripper(start, yaw, PAD_GAP_CLOSED)
        self.gripper.park()
        return ok

    def grasp(self, xy: np.ndarray | tuple[float, float], angle: float, surface_z: float) -> ActionOutcome:
        """Top-down grasp at ``xy`` (metres, world) with the jaw's closing axis along the world
        direction (sin angle, cos angle), i.e. ``angle`` is the image-plane angle atan2(d_row, d_col)
        of the closing axis (docs/REFERENCE.md §5: angle 0 closes along world y). The pads descend to
        ``grasp_depth`` below ``surface_z`` (metres above the table), close, and lift. Success only
        when the *target* is held; a retrieved target is moved to ``BIN``.

        As a force-limited gripper does, the pads hold what they stopped on: during the lift they are
        driven ``grasp_squeeze`` inside their measured gap, never towards fully closed, so a block
        that slips falls out instead of being shot out by pads snapping shut. A block counts as held
        when it is lifted above ``grasp_success_height`` between both pads; whatever else the pads
        still touch after the lift is put down (``release``) before the gripper leaves."""
        cfg = self.config
        yaw = -angle  # the gripper's closing axis is its local y: R(yaw) y = (sin angle, cos angle)
        top = np.array([xy[0], xy[1], cfg.lift_height], dtype=float)
        bottom = np.array([xy[0], xy[1], max(surface_z - cfg.grasp_depth, 0.002)], dtype=float)
        g = self.gripper
        if not self._place_gripper(top, yaw, PAD_GAP_OPEN):
            return ActionOutcome(False, "start_in_collision")
        steps = self._move(top, bottom, yaw, cfg.move_speed, stop_on_force=cfg.guard_force)
        g.set_spinning_friction(cfg.pad_spinning)
        # Close: the pads move together under a limited force and stop on whatever is between them.
        here = g.tip.copy()
        steps += self._move(here, here, yaw, cfg.move_speed, (PAD_GAP_OPEN, PAD_GAP_CLOSED), cfg.finger_force)
        self.step(20)
        lift = np.array([here[0], here[1], cfg.lift_height])
        steps += 20 + self._move(here, lift, yaw, cfg.move_speed, pad_force=cfg.finger_force,
                                 squeeze=cfg.grasp_squeeze)
        pos = self.positions()
        between = set(g.held(self.bodies))
        held = tuple(i for i in np.flatnonzero(pos[:, 2] > cfg.grasp_success_height).tolist()
                     if self.blocks[i].body in between)
        success = self.target_index in held
        c = self.client
        for i in held:  # whatever was lifted leaves the table, as the reference drops it off the table
            b = self.blocks[i].body
            p.resetBasePositionAndOrientation(b, (BIN[0], BIN[1] + 0.06 * i, BIN[2]), (0, 0, 0, 1),
                                              physicsClientId=c)
            p.resetBaseVelocity(b, (0, 0, 0), (0, 0, 0), physicsClientId=c)
        steps += self._release(here, yaw)
        g.set_spinning_friction(0.0)
        g.park()
        steps += self.settle()
        return self._finish(steps, success=success, held=held)

    def _release(self, down: np.ndarray, yaw: float) -> int:
        """Put down what the pads still touch after a lift that held nothing of it (a tilted block
        on one pad, a block wedged between them), so that parking, a teleport, never flings it:
        ``release`` ``open`` opens the pads where they are and lets it fall; ``lower`` first carries it
        back down to the grasp height ``down`` (metres, world). Then the pads rise, open, at
        ``move_speed``, to the lift height. Returns the steps taken (0 when nothing touches)."""
        g, cfg = self.gripper, self.config
        if not g.touching(self.bodies):
            return 0
        steps = 0
        tip = g.tip.copy()
        if cfg.release == "lower":
            steps += self._move(tip, down, yaw, cfg.move_speed, pad_force=cfg.finger_force, squeeze=cfg.grasp_squeeze)
            tip = g.tip.copy()
        steps += self._move(tip, tip, yaw, cfg.move_speed, (g.gap, PAD_GAP_OPEN), cfg.finger_force)
        up = np.array([tip[0], tip[1], max(cfg.lift_height, tip[2])])
        steps += self._move(tip, up, yaw, cfg.move_speed)
        return steps + self.settle(cfg.release_steps)


__all__ = ["ActionOutcome", "Motions", "BIN"]
