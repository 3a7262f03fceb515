"""The safety envelope: every motion command is checked here before a backend moves anything.

Checked: fingertip positions inside a box around the workspace (x, y, z), push length, and the
speeds and accelerations a backend commands. A violation raises ``SafetyError`` naming the command,
the field and the limit (``robot.envelope.<field>`` in the config), and nothing is executed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass


class SafetyError(ValueError):
    """A command outside the safety envelope; raised before any motion."""


@dataclass(frozen=True)
class SafetyEnvelope:
    """Limits, metres, radians and seconds, world frame (``conf/robot/*.yaml`` ``envelope``).

    Attributes:
        x, y: fingertip position range, metres: the workspace (0.276..0.724 x -0.224..0.224) plus
            a push length (0.10 m) and 1 cm, since a sampled push may end beyond the edge.
        z: fingertip height range, metres above the table (lowest: the push / grasp depth; highest:
            the approach height).
        max_push: longest push, metres (pushes are 0.10 m, docs/REFERENCE.md §6).
        max_speed: fastest tool speed, m/s. max_acceleration: m/s^2.
        push_z: the fingertip height of a push, metres above the table (§5: 1 cm).
    """

    x: tuple[float, float] = (0.17, 0.83)
    y: tuple[float, float] = (-0.33, 0.33)
    z: tuple[float, float] = (0.002, 0.30)
    max_push: float = 0.12
    max_speed: float = 0.25
    max_acceleration: float = 1.2
    push_z: float = 0.01

    def __post_init__(self) -> None:
        for name in ("x", "y", "z"):
            lo, hi = (float(v) for v in getattr(self, name))
            if not lo < hi:
                raise ValueError(f"safety envelope {name} range must have low < high, got {(lo, hi)}")
            object.__setattr__(self, name, (lo, hi))
        if not self.z[0] <= self.push_z <= self.z[1]:
            raise ValueError(f"safety envelope push_z={self.push_z} outside z range {self.z}")
        for name in ("max_push", "max_speed", "max_acceleration"):
            if not float(getattr(self, name)) > 0:
                raise ValueError(f"safety envelope {name} must be positive, got {getattr(self, name)!r}")

    def check_point(self, command: str, point: tuple[float, ...]) -> None:
        """Refuse a fingertip target ``point`` (x, y[, z]) outside the box."""
        if not all(math.isfinite(float(v)) for v in point):
            raise SafetyError(f"{command}: non-finite target {tuple(point)}")
        for name, value in zip(("x", "y", "z"), point, strict=False):
            lo, hi = getattr(self, name)
            if not lo <= float(value) <= hi:
                raise SafetyError(f"{command}: target {name}={float(value):.4f} m outside the safety envelope "
                                  f"[{lo}, {hi}] (robot.envelope.{name})")

    def check_push(self, start: tuple[float, float], end: tuple[float, float]) -> None:
        """Refuse a push whose ends leave the box or that is longer than ``max_push``."""
        self.check_point("push start", (*start, self.push_z))
        self.check_point("push end", (*end, self.push_z))
        length = math.hypot(float(end[0]) - float(start[0]), float(end[1]) - float(start[1]))
        if length > self.max_push:
            raise SafetyError(f"push: length {length:.4f} m exceeds the safety envelope's max_push "
                              f"{self.max_push} m (robot.envelope.max_push)")

    def check_grasp(self, position: tuple[float, float, float], yaw: float) -> None:
        """Refuse a grasp target outside the box."""
        if not math.isfinite(float(yaw)):
            raise SafetyError(f"grasp: non-finite yaw {yaw!r}")
        self.check_point("grasp", position)

    def check_motion(self, command: str, speed: float, acceleration: float | None = None) -> None:
        """Refuse a tool speed (m/s) or acceleration (m/s^2) above the limits."""
        if not 0 < float(speed) <= self.max_speed:
            raise SafetyError(f"{command}: speed {float(speed)} m/s outside (0, {self.max_speed}] "
                              f"(robot.envelope.max_speed)")
        if acceleration is not None and not 0 < float(acceleration) <= self.max_acceleration:
            raise SafetyError(f"{command}: acceleration {float(acceleration)} m/s^2 outside "
                              f"(0, {self.max_acceleration}] (robot.envelope.max_acceleration)")


__all__ = ["SafetyEnvelope", "SafetyError"]
