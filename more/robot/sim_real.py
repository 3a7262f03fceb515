"""``robot=sim_real``: a separate PyBullet world that plays reality, seen only through its camera.

Reality differs from the planner's model the way a lab does: every block's friction, mass and
footprint are a little off, the camera sits slightly away from where its hand-eye calibration says,
and its images carry RealSense-like noise (docs/REFERENCE.md §4: RGB N(0, 3), depth N(0, 3 mm)). The
robot hands out frames and grasp outcomes only (``more.robot.base.Robot``); the true poses stay inside
(``hidden_truth`` exists to score perception afterwards and is not part of the interface).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from more.robot.base import PushResult
from more.robot.safety import SafetyEnvelope
from more.world.blocks import BlockShape
from more.world.bullet import p
from more.world.camera import REALSENSE_D455, Camera, euler_to_matrix
from more.world.cases import Case
from more.world.config import SimConfig
from more.world.frame import Frame
from more.world.heightmap import PlacedBlock
from more.world.render import render
from more.world.world import World


@dataclass(frozen=True)
class Perturbation:
    """How reality departs from the model; each trial draws its own values from the trial seed.

    Attributes:
        friction: each block's friction is the model's times U(1 - f, 1 + f).
        mass: each block's mass is the model's times U(1 - m, 1 + m).
        size: each block's footprint grows or shrinks by U(-s, s) metres along each of its axes.
        camera_position: the camera's true position is the calibrated one plus N(0, s^2) per axis, metres.
        camera_rotation: ... and its true orientation the calibrated one rotated by N(0, s^2) about each
            axis, radians.
        rgb_std: colour noise, 0-255 units. depth_std: depth noise, metres.
    """

    friction: float = 0.1
    mass: float = 0.2
    size: float = 0.0015
    camera_position: float = 0.001
    camera_rotation: float = math.radians(0.1)
    rgb_std: float = 3.0
    depth_std: float = 0.003

    def __post_init__(self) -> None:
        for name in ("friction", "mass", "size", "camera_position", "camera_rotation", "rgb_std", "depth_std"):
            if float(getattr(self, name)) < 0:
                raise ValueError(f"perturbation {name} must be >= 0, got {getattr(self, name)!r}")
        if self.friction >= 1 or self.mass >= 1:
            raise ValueError("perturbation friction and mass are relative spreads below 1")

    @classmethod
    def none(cls) -> Perturbation:
        """Reality equal to the model, noiseless camera."""
        return cls(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class TrueObject:
    """An object of the hidden world, for scoring perception: its index in the case file, shape name,
    colour (0-255), planar pose (x, y metres, yaw radians, world) and its true (perturbed) geometry."""

    index: int
    shape: str
    rgb: tuple[int, int, int]
    x: float
    y: float
    yaw: float
    geometry: BlockShape | None = None


@dataclass
class SimRealRobot:
    """The simulated reality (see the module docstring).

    Attributes:
        camera: the camera *as calibrated* (intrinsics and pose reported in every ``Frame``).
        perturbation: how reality departs from the model.
        envelope: the safety envelope every command is checked against.
        sim: physics settings of the hidden world (visual shapes are switched on for the camera).
    """

    camera: Camera = REALSENSE_D455
    perturbation: Perturbation = field(default_factory=Perturbation)
    envelope: SafetyEnvelope = field(default_factory=SafetyEnvelope)
    sim: SimConfig = field(default_factory=SimConfig)

    def __post_init__(self) -> None:
        self._world = World(replace(self.sim, visuals=True))
        self._true_camera = self.camera
        self._noise = np.random.default_rng(0)

    # --- Robot ------------------------------------------------------------------------------------
    def reset(self, case: Case, seed: int) -> None:
        """Build ``case`` with this trial's perturbations (all drawn from ``seed``)."""
        pert = self.perturbation
        rng = np.random.default_rng([seed, 0x5EA1])
        self._noise = np.random.default_rng([seed, 0xCA3])
        world = self._world
        shapes = []
        for o in case.objects:
            nominal = o.geometry
            half = nominal.half_extents[:2]
            sx, sy = 1 + rng.uniform(-pert.size, pert.size, 2) / (2 * half)
            shapes.append(nominal.scaled(float(sx), float(sy)))
        world.load(case, shapes)
        cfg = self.sim
        for b in world.blocks:
            p.changeDynamics(b.body, -1, lateralFriction=cfg.object_friction * rng.uniform(1 - pert.friction,
                                                                                            1 + pert.friction),
                             mass=cfg.object_mass * rng.uniform(1 - pert.mass, 1 + pert.mass),
                             physicsClientId=world.client)
        offset = rng.normal(0.0, pert.camera_position, 3)
        tilt = euler_to_matrix(tuple(rng.normal(0.0, pert.camera_rotation, 3)))
        cam = self.camera
        self._true_camera = replace(cam, position=tuple(cam.t + offset), rotation=tuple(map(tuple, tilt @ cam.R)),
                                    rgb_std=pert.rgb_std, depth_std=pert.depth_std)
        self.home()

    def observe(self) -> Frame:
        """Render the true camera (noise on), report the calibrated one; no return -> depth 0."""
        shot = render(self._world.client, self._true_camera, self._noise)
        depth = np.where(shot.seg >= 0, shot.depth, 0.0).astype(np.float32)
        return Frame(shot.rgb, depth, self.camera.intrinsics, self.camera.world_from_camera)

    def push(self, start: tuple[float, float], end: tuple[float, float]) -> PushResult:
        self.envelope.check_push(start, end)
        out = self._world.push(start, end)
        return PushResult(out.valid, out.reason)

    def grasp(self, position: tuple[float, float, float], yaw: float) -> bool:
        self.envelope.check_grasp(position, yaw)
        # World.grasp closes along (sin a, cos a) and descends grasp_depth below the given surface.
        angle = math.pi / 2 - float(yaw)
        out = self._world.grasp(position[:2], angle, float(position[2]) + self.sim.grasp_depth)
        return bool(out.valid and out.held)

    def home(self) -> None:
        self._world.gripper.park()

    def close(self) -> None:
        self._world.close()

    # --- scoring only -----------------------------------------------------------------------------
    def hidden_truth(self) -> list[TrueObject]:
        """The objects still on the table, true poses: for scoring perception, never for planning."""
        out = []
        for k, (b, pos, quat) in enumerate(zip(self._world.blocks, *self._poses(), strict=True)):
            if not self._world.workspace.contains_xy(pos[:2]) or pos[2] > 0.2:
                continue
            rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
            out.append(TrueObject(k, b.shape.name, b.rgb, float(pos[0]), float(pos[1]),
                                  math.atan2(rot[1, 0], rot[0, 0]), b.shape))
        return out

    def hidden_blocks(self) -> list[PlacedBlock]:
        """Every true block at its true pose: for the recording's side-by-side view, never for planning."""
        return self._world.placed_blocks()

    def _poses(self) -> tuple[list[np.ndarray], list[tuple]]:
        c = self._world.client
        poses = [p.getBasePositionAndOrientation(b.body, physicsClientId=c) for b in self._world.blocks]
        return [np.array(q[0]) for q in poses], [q[1] for q in poses]

    def __enter__(self) -> SimRealRobot:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["SimRealRobot", "Perturbation", "TrueObject"]
