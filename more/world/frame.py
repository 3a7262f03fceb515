"""What a robot's RGB-D camera hands out: one capture with the calibration it was taken under.

Frames are the only view of reality the robot stage gets (``more.robot.base.Robot.observe``); the
camera model and the frames it uses are ``more.world.camera``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from more.world.camera import Intrinsics


@dataclass(frozen=True)
class Frame:
    """One RGB-D capture, depth registered to colour."""

    rgb: np.ndarray
    """``[H, W, 3]`` uint8 colour."""
    depth: np.ndarray
    """``[H, W]`` float32 metres along the optical axis; 0 where the sensor has no return."""
    intrinsics: Intrinsics
    """Of both images."""
    world_from_camera: np.ndarray
    """``[4, 4]`` extrinsics from the hand-eye calibration, metres (camera frame: x right, y down,
    z forward), i.e. what the calibration *believes*; the true pose may differ."""


__all__ = ["Frame"]
