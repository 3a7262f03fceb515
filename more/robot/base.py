"""The robot interface the robot stage drives: a camera and two motion primitives in world metres.

What a planner may know of reality is exactly what ``Robot`` gives: RGB-D frames with the camera's
calibration (``more.world.frame.Frame``), and whether a grasp held something. No backend hands out
object poses; the simulated stand-in for reality (``more.robot.sim_real``) keeps its own only for
scoring perception afterwards.

World frame: the robot base frame, z up, table top at z = 0, workspace as ``more.world.workspace``
(the paper's arm stands at the origin in front of the workspace, docs/REFERENCE.md §5).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from more.robot.safety import SafetyEnvelope

if TYPE_CHECKING:
    from more.world.cases import Case
    from more.world.frame import Frame


@dataclass(frozen=True)
class PushResult:
    """Attributes: executed: the motion ran to its end; reason: why not (``force_guard``,
    ``start_in_collision``, ``fault``), or ``""``."""

    executed: bool
    reason: str = ""


class Robot(Protocol):
    """A robot with a fixed RGB-D camera over the workspace. Every motion command is checked against
    ``envelope`` before anything moves (``SafetyError`` otherwise)."""

    envelope: SafetyEnvelope

    def reset(self, case: Case, seed: int) -> None:
        """Lay out ``case`` and go home: the simulated reality builds it with perturbations drawn from
        ``seed``; a real robot asks the operator to place the blocks (``case`` is the layout to
        build, never an observation)."""
        ...

    def observe(self) -> Frame:
        """Capture one frame (the arm out of view)."""
        ...

    def push(self, start: tuple[float, float], end: tuple[float, float]) -> PushResult:
        """Push in a straight line from ``start`` to ``end`` (x, y, metres, world) with the closed
        fingers side by side across the push direction, fingertips ``envelope.push_z`` above the table
        (docs/REFERENCE.md §5 PUSH), then return home."""
        ...

    def grasp(self, position: tuple[float, float, float], yaw: float) -> bool:
        """Top-down grasp: open, descend until the fingertip centre is at ``position`` (x, y, z metres,
        world), close with the closing axis at world angle ``yaw`` (radians, from +x towards +y), lift,
        and move what is held out of the workspace (§5 GRASP). True when the gripper held something
        after the lift; which object it was is for perception to tell."""
        ...

    def home(self) -> None:
        """Move to the home pose, out of the camera's view."""
        ...

    def close(self) -> None:
        """Release the hardware (or the simulator)."""
        ...


__all__ = ["Robot", "PushResult"]
