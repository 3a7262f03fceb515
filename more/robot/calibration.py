"""Hand-eye calibration of the fixed camera: a YAML or JSON file (``conf/robot/calibration_example.yaml``),
read and checked field by field; errors name the file and the field."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from more.infra.atomic import write_text
from more.world.camera import REALSENSE_D455, Intrinsics

_INTRINSICS = tuple(f.name for f in fields(Intrinsics))  # width, height, fx, fy, cx, cy


class CalibrationError(ValueError):
    """A malformed hand-eye calibration file; the message names the file and the field."""


@dataclass(frozen=True)
class Calibration:
    """Hand-eye calibration. world_from_camera: 4x4 rows, metres, OpenCV camera frame (x right, y down,
    z forward); intrinsics: override the stream's (None: the camera's); depth_scale: metres per raw depth
    unit (None: the device's)."""

    world_from_camera: tuple[tuple[float, ...], ...]
    intrinsics: Intrinsics | None = None
    depth_scale: float | None = None

    @property
    def matrix(self) -> np.ndarray:
        """``[4, 4]`` world-from-camera transform."""
        return np.array(self.world_from_camera, dtype=float)


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _calibration_from(data: Any, where: str) -> Calibration:
    """Validate a parsed calibration mapping; errors name ``where`` (the file) and the field."""
    if not isinstance(data, Mapping) or "world_from_camera" not in data:
        raise CalibrationError(f"{where}: world_from_camera is missing")
    unknown = sorted(set(data) - {"world_from_camera", "intrinsics", "depth_scale", "notes"})
    if unknown:
        raise CalibrationError(f"{where}: unknown field(s) {unknown} (known: world_from_camera, intrinsics, "
                               "depth_scale, notes)")
    try:
        m = np.array(data["world_from_camera"], dtype=float)
    except (TypeError, ValueError):
        m = np.zeros(0)
    if m.shape != (4, 4) or not np.isfinite(m).all() or not np.allclose(m[3], [0, 0, 0, 1]):
        raise CalibrationError(f"{where}: world_from_camera must be a 4x4 matrix with last row 0 0 0 1")
    if not np.allclose(m[:3, :3] @ m[:3, :3].T, np.eye(3), atol=1e-3) or np.linalg.det(m[:3, :3]) < 0:
        raise CalibrationError(f"{where}: world_from_camera's upper-left 3x3 must be a rotation matrix")
    intr, raw = None, data.get("intrinsics")
    if raw is not None:
        if not isinstance(raw, Mapping) or set(raw) != set(_INTRINSICS):
            raise CalibrationError(f"{where}: intrinsics must be a mapping of exactly {', '.join(_INTRINSICS)}")
        for k, v in raw.items():
            if not _number(v) or (k in ("width", "height") and (v != int(v) or v <= 0)) or (k[0] == "f" and v <= 0):
                raise CalibrationError(f"{where}: intrinsics.{k} must be a finite number (width, height: "
                                       f"positive integers; fx, fy > 0), got {v!r}")
        intr = Intrinsics(int(raw["width"]), int(raw["height"]), *(float(raw[k]) for k in _INTRINSICS[2:]))
    scale = data.get("depth_scale")
    if scale is not None and not (_number(scale) and scale > 0):
        raise CalibrationError(f"{where}: depth_scale must be a positive number (metres per unit), got {scale!r}")
    return Calibration(tuple(tuple(float(v) for v in row) for row in m), intr, None if scale is None else float(scale))


def load_calibration(path: str | Path) -> Calibration:
    """Read a YAML or JSON hand-eye calibration (``conf/robot/calibration_example.yaml``)."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except yaml.YAMLError as e:
        raise CalibrationError(f"{path}: not valid YAML/JSON ({e})") from None
    return _calibration_from(data, str(path))


def save_calibration(calibration: Calibration, path: str | Path) -> None:
    """Write ``calibration`` as JSON (``.json``) or YAML (otherwise); floats round-trip exactly."""
    data: dict[str, Any] = {"world_from_camera": [[float(v) for v in row] for row in calibration.world_from_camera]}
    if calibration.intrinsics is not None:  # plain numbers: numpy scalars are not YAML
        data["intrinsics"] = {k: (int if k in ("width", "height") else float)(getattr(calibration.intrinsics, k))
                              for k in _INTRINSICS}
    if calibration.depth_scale is not None:
        data["depth_scale"] = float(calibration.depth_scale)
    path = Path(path)
    write_text(path, json.dumps(data, indent=2) if path.suffix == ".json" else yaml.safe_dump(data, sort_keys=False))


def nominal_calibration() -> Calibration:
    """The simulation's nominal D455 (``REALSENSE_D455``): 0.7 m above (0.5, 0), looking down."""
    cam = REALSENSE_D455
    return Calibration(tuple(tuple(float(v) for v in row) for row in cam.world_from_camera), cam.intrinsics)
