"""A floating Robotiq-2F-85-like gripper: two finger pads driven by fixed constraints
(docs/DESIGN.md §3, docs/REFERENCE.md §5).

Frames: the gripper's *tip* is the point midway between the two pads at the height of their lower
faces. The gripper's local x is the push direction, local y the closing axis, z up. Pads are 0.022 m
along x, 0.015 m along y, 0.05 m tall; the pad-centre gap is 0.096 m open and 0.013 m closed.

Each pad is its own rigid body (maximal coordinates) held by a fixed constraint whose target follows
the tip; closing moves the two targets together with a limited force, so the pads stop on an object
and squeeze it. Rigid bodies, unlike a jointed multibody, take a teleport without stale link
colliders, which keeps snapshot replay exact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from more.world.bullet import p
from more.world.config import SimConfig

PAD_SIZE = (0.022, 0.015, 0.05)
"""Pad box (x across the jaw, y along the closing axis, z), metres."""
PAD_GAP_OPEN = 0.096
PAD_GAP_CLOSED = 0.013
"""Pad-centre gaps, metres (docs/REFERENCE.md §5, measured on the real 2F-85 model)."""
PAD_MASS = 0.3
PARK_POSITION = (0.0, 0.0, 1.0)
"""Where the gripper waits between actions: far above and outside the workspace."""


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """Quaternion of a rotation by ``yaw`` radians about world z."""
    return (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))


@dataclass
class Gripper:
    """The two pads in one client. Moved only through their constraints during an action (teleporting
    them each step would fling objects), except for the single teleport to a free start pose."""

    pads: tuple[int, int]
    constraints: tuple[int, int]
    client: int
    config: SimConfig
    tip: np.ndarray
    yaw: float = 0.0
    gap: float = PAD_GAP_OPEN

    @classmethod
    def build(cls, client: int, config: SimConfig) -> Gripper:
        half = [s / 2 for s in PAD_SIZE]
        col = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        vis = p.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=(0.15, 0.15, 0.15, 1),
                                  physicsClientId=client)
        pads, cons = [], []
        for _ in range(2):
            body = p.createMultiBody(PAD_MASS, col, vis, basePosition=PARK_POSITION,
                                     physicsClientId=client)
            p.changeDynamics(body, -1, lateralFriction=config.pad_friction,
                             activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client)
            cons.append(p.createConstraint(body, -1, -1, -1, p.JOINT_FIXED, (0, 0, 0), (0, 0, 0), PARK_POSITION,
                                           physicsClientId=client))
            pads.append(body)
        # Closed pads overlap by 2 mm (13 mm centre gap, 15 mm pads), as the real pads' compliant skins do.
        p.setCollisionFilterPair(pads[0], pads[1], -1, -1, 0, physicsClientId=client)
        g = cls((pads[0], pads[1]), (cons[0], cons[1]), client, config, np.array(PARK_POSITION, float))
        g.teleport(PARK_POSITION, 0.0, PAD_GAP_OPEN)
        return g

    @staticmethod
    def _pad_poses(tip: np.ndarray, yaw: float, gap: float) -> list[tuple[tuple[float, float, float], tuple]]:
        """Both pads' centres and orientation for a tip pose. Called every physics step of an
        action, so in plain floats: the same IEEE operations, in the same order, as
        ``tip + (0, 0, h) + s gap / 2 (-sin yaw, cos yaw, 0)`` on arrays, at half the cost."""
        x, y, z = (float(v) + d for v, d in zip(tip, (0.0, 0.0, PAD_SIZE[2] / 2), strict=True))
        ax, ay = -math.sin(yaw), math.cos(yaw)  # local y in the world
        q = yaw_quaternion(yaw)
        return [((x + h * ax, y + h * ay, z + h * 0.0), q) for h in (s * gap / 2 for s in (1.0, -1.0))]

    def teleport(self, tip: tuple[float, float, float] | np.ndarray, yaw: float, gap: float) -> None:
        """Place the tip at ``tip`` (metres, world), ``yaw`` (radians about z), pad-centre ``gap`` (m)."""
        for body, (pos, q) in zip(self.pads, self._pad_poses(tip, yaw, gap), strict=True):
            p.resetBasePositionAndOrientation(body, pos, q, physicsClientId=self.client)
            p.resetBaseVelocity(body, (0, 0, 0), (0, 0, 0), physicsClientId=self.client)
        self.drive(tip, yaw, gap)

    def drive(self, tip: tuple[float, float, float] | np.ndarray, yaw: float, gap: float | None = None,
              pad_force: float | None = None) -> None:
        """Set the constraint targets for the tip (metres, world; yaw radians; gap metres).
        ``pad_force`` limits the constraint force (newtons), default ``gripper_force``."""
        self.tip, self.yaw = np.asarray(tip, float), yaw
        if gap is not None:
            self.gap = min(max(float(gap), PAD_GAP_CLOSED), PAD_GAP_OPEN)  # np.clip's value, without its overhead
        force = self.config.gripper_force if pad_force is None else pad_force
        for con, (pos, q) in zip(self.constraints, self._pad_poses(self.tip, yaw, self.gap), strict=True):
            p.changeConstraint(con, jointChildPivot=pos, jointChildFrameOrientation=q, maxForce=force,
                               physicsClientId=self.client)

    def park(self) -> None:
        self.teleport(PARK_POSITION, 0.0, PAD_GAP_OPEN)

    def pad_positions(self) -> np.ndarray:
        """``[2, 3]`` pad centres, metres, world."""
        return np.array([p.getBasePositionAndOrientation(b, physicsClientId=self.client)[0] for b in self.pads])

    def measured_gap(self) -> float:
        """Current pad-centre distance, metres."""
        a, b = self.pad_positions()
        return float(np.linalg.norm((a - b)[:2]))

    def set_spinning_friction(self, value: float) -> None:
        for b in self.pads:
            p.changeDynamics(b, -1, spinningFriction=value, physicsClientId=self.client)

    def contact_force(self) -> float:
        """Sum of normal forces on both pads from every contact, newtons."""
        return float(sum(c[9] for b in self.pads for c in p.getContactPoints(bodyA=b, physicsClientId=self.client)))

    def held(self, bodies: list[int]) -> list[int]:
        """Bodies among ``bodies`` that both pads touch (within 0.5 mm): held between them."""
        return [b for b in bodies
                if all(p.getClosestPoints(pad, b, 0.0005, physicsClientId=self.client) for pad in self.pads)]

    def touching(self, bodies: list[int]) -> list[int]:
        """Bodies among ``bodies`` that a pad penetrates or touches (within 0.5 mm)."""
        return [b for b in bodies
                if any(p.getClosestPoints(pad, b, 0.0005, physicsClientId=self.client) for pad in self.pads)]
