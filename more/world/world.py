"""The simulated tabletop: one PyBullet client owning the table, the blocks and the gripper.

Units: metres and radians, world frame (z up, table top at z = 0, workspace per ``Workspace``).
Physics is advanced by step counts, never wall clock. Loading, snapshots and the exact-replay rebuild
share the client's body bookkeeping (ids, shapes) and live here; the gripper's pushes and grasps,
each followed by settling and a blow-up check and reporting an ``ActionOutcome``, are
``more.world.motions``'s, mixed into ``World``.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import zlib
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from more.infra.atomic import write_text
from more.world.blocks import SHAPES, BlockShape, mesh_obj_text
from more.world.bullet import connect, p
from more.world.config import SimConfig
from more.world.gripper import Gripper
from more.world.heightmap import PlacedBlock, rasterise
from more.world.motions import Motions
from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace

if TYPE_CHECKING:  # more.cases imports more.world: no runtime import back
    from more.world.cases import Case

FLOOR_Z = -0.0005
"""Top of the collision floor, metres (docs/REFERENCE.md §1)."""
FLOOR_HALF = (3.0, 3.0, 0.05)
"""Half extents of the floor slab, metres: far wider than the blow-up radius."""


@dataclass(frozen=True)
class Snapshot:
    """Exact dynamic state of every block: ``state[k]`` = position (3, m), quaternion (4, xyzw),
    linear velocity (3, m/s), angular velocity (3, rad/s) of the case's k-th object, world frame."""

    state: np.ndarray

    def positions(self) -> np.ndarray:
        """``[n, 3]`` object positions, metres, world."""
        return self.state[:, :3]


@dataclass(frozen=True)
class Scene:
    """What a second world needs to hold the same blocks as a loaded one (``World.adopt``): each
    object's shape and colour in case order, and the target's index. Picklable: planning workers
    receive it once per loaded case."""

    blocks: tuple[tuple[BlockShape, tuple[int, int, int]], ...]
    target_index: int


@dataclass
class _Block:
    body: int
    shape: BlockShape
    rgb: tuple[int, int, int]


@dataclass
class World(Motions):
    """A PyBullet world with the blocks of one case. Create one per use (execution, planning).

    Attributes:
        blocks: the case's objects in file order (``.body`` PyBullet id, ``.shape``, ``.rgb`` 0-255).
        target_index: index of the target in ``blocks``; its seg label is ``target_index + 1``.
        steps: physics steps taken since creation (a diagnostic).
    """

    config: SimConfig = field(default_factory=SimConfig)
    workspace: Workspace = WORKSPACE

    def __post_init__(self) -> None:
        self.client = connect(self.config.gui)
        self._asset_dir: str | None = None
        self.blocks: list[_Block] = []
        self.target_index = 0
        self._scene = Scene((), 0)
        self.steps = 0
        self._reset_physics()

    def _reset_physics(self) -> None:
        """Empty the physics world and rebuild floor and gripper."""
        c, cfg = self.client, self.config
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -9.8, physicsClientId=c)
        # A zero residual threshold runs every solver iteration, so no body's convergence can change
        # how long another body's contacts are solved.
        p.setPhysicsEngineParameter(fixedTimeStep=cfg.time_step, numSolverIterations=cfg.solver_iterations,
                                    numSubSteps=0, deterministicOverlappingPairs=1, solverResidualThreshold=0.0,
                                    physicsClientId=c)
        # A thin slab rather than GEOM_PLANE: same contact, 5x cheaper to create on every restore.
        floor_shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=FLOOR_HALF, physicsClientId=c)
        self.floor = p.createMultiBody(0, floor_shape, basePosition=(0, 0, FLOOR_Z - FLOOR_HALF[2]),
                                       useMaximalCoordinates=True, physicsClientId=c)
        p.changeDynamics(self.floor, -1, lateralFriction=cfg.table_friction, restitution=cfg.table_restitution,
                         linearDamping=cfg.table_damping, angularDamping=cfg.table_damping, physicsClientId=c)
        self.gripper = Gripper.build(c, cfg)
        self._shape_ids: dict[BlockShape, tuple[int, int]] = {}

    # --- scene --------------------------------------------------------------------------------
    def load(self, case: Case, shapes: Sequence[BlockShape] | None = None) -> int:
        """Replace the scene by ``case``'s objects (a ``more.cases.Case``), placed at their poses, then
        settled. ``shapes`` replaces the named shape of each object (the robot stage's reality uses
        resized blocks). Returns the settling steps spent."""
        self._reset_physics()
        if shapes is None:
            shapes = [o.geometry for o in case.objects]
        elif len(shapes) != len(case.objects):
            raise ValueError(f"{len(shapes)} shapes for the {len(case.objects)} objects of case {case.name!r}")
        self.blocks = [_Block(-1, shape, tuple(int(round(255 * v)) for v in o.rgb))
                       for o, shape in zip(case.objects, shapes, strict=True)]
        state = np.zeros((len(case.objects), 13))
        for k, o in enumerate(case.objects):
            state[k, :3] = o.position
            state[k, 3:7] = p.getQuaternionFromEuler(o.euler)
        self._spawn(state)
        self.target_index = case.target_index
        self._scene = Scene(tuple((b.shape, b.rgb) for b in self.blocks), self.target_index)
        steps = self.settle(self.config.load_settle_steps)
        self.restore(self.snapshot())
        return steps

    def _shape(self, shape: BlockShape) -> tuple[int, int]:
        if shape not in self._shape_ids:
            c = self.client
            visuals = self.config.visuals or self.config.gui
            if shape.kind == "box":
                he = shape.half_extents.tolist()
                col = p.createCollisionShape(p.GEOM_BOX, halfExtents=he, physicsClientId=c)
                vis = p.createVisualShape(p.GEOM_BOX, halfExtents=he, physicsClientId=c) if visuals else -1
            elif shape.kind == "cylinder":
                r = float(shape.half_extents[0])
                col = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=shape.height, physicsClientId=c)
                vis = (p.createVisualShape(p.GEOM_CYLINDER, radius=r, length=shape.height, physicsClientId=c)
                       if visuals else -1)
            else:
                path = self._mesh_file(shape)
                col = p.createCollisionShape(p.GEOM_MESH, fileName=path, physicsClientId=c)
                vis = p.createVisualShape(p.GEOM_MESH, fileName=path, physicsClientId=c) if visuals else -1
            self._shape_ids[shape] = (col, vis)
        return self._shape_ids[shape]

    def _mesh_file(self, shape: BlockShape) -> str:
        # PyBullet builds a compound of convex hulls from an OBJ with one group per part; meshes are
        # generated from ``blocks`` (no asset files shipped) into a per-process folder.
        if self._asset_dir is None:
            self._asset_dir = tempfile.mkdtemp(prefix="more-blocks-")
        nominal = shape == SHAPES.get(shape.name)
        stem = shape.name if nominal else f"{shape.name}-{zlib.crc32(repr(shape.parts).encode()):08x}"
        path = os.path.join(self._asset_dir, f"{stem}.obj")
        if not os.path.exists(path):
            write_text(path, mesh_obj_text(shape))
        return path

    def _spawn(self, state: np.ndarray) -> None:
        """Create every block at its ``state`` row (pose and velocity, see ``Snapshot``). Blocks of one
        shape are made in a single batch call (8x cheaper than one call per body); the creation
        order is therefore by shape, then case order -- the same every time."""
        c, cfg = self.client, self.config
        groups: dict[BlockShape, list[int]] = {}
        for k, b in enumerate(self.blocks):
            groups.setdefault(b.shape, []).append(k)
        for idx in groups.values():
            col, vis = self._shape(self.blocks[idx[0]].shape)
            ids = p.createMultiBody(cfg.object_mass, col, vis, batchPositions=[state[k, :3].tolist() for k in idx],
                                    useMaximalCoordinates=True, physicsClientId=c)
            for k, body in zip(idx, ids, strict=True):
                self.blocks[k].body = body
        vis_on = cfg.visuals or cfg.gui
        for b, s in zip(self.blocks, state, strict=True):
            p.resetBasePositionAndOrientation(b.body, s[:3], s[3:7], physicsClientId=c)
            p.resetBaseVelocity(b.body, s[7:10], s[10:13], physicsClientId=c)
            if vis_on:
                p.changeVisualShape(b.body, -1, rgbaColor=(*(v / 255 for v in b.rgb), 1), physicsClientId=c)
            p.changeDynamics(b.body, -1, lateralFriction=cfg.object_friction,
                             rollingFriction=cfg.object_rolling_friction,
                             spinningFriction=cfg.object_spinning_friction,
                             activationState=p.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=c)

    def scene(self) -> Scene:
        """The loaded blocks, for ``adopt`` (the same object until the next ``load``)."""
        return self._scene

    def adopt(self, scene: Scene, snap: Snapshot) -> None:
        """Hold another world's blocks (``scene``) in the state ``snap``, without settling: a planning
        worker's copy of the planning world replays that world's transitions exactly."""
        self.blocks = [_Block(-1, shape, rgb) for shape, rgb in scene.blocks]
        self.target_index = scene.target_index
        self._scene = scene
        self.restore(snap)

    @property
    def bodies(self) -> list[int]:
        return [b.body for b in self.blocks]

    @property
    def n_objects(self) -> int:
        return len(self.blocks)

    # --- state ----------------------------------------------------------------------------------
    def snapshot(self) -> Snapshot:
        """Copy of every block's pose and velocity (the gripper is always parked between actions)."""
        c = self.client
        rows = []
        for b in self.blocks:
            pos, quat = p.getBasePositionAndOrientation(b.body, physicsClientId=c)
            lin, ang = p.getBaseVelocity(b.body, physicsClientId=c)
            rows.append((*pos, *quat, *lin, *ang))
        return Snapshot(np.array(rows, dtype=float).reshape(len(self.blocks), 13))

    def restore(self, snap: Snapshot) -> None:
        """Put every block back exactly to ``snap``; replay from here is identical (no steps taken).

        The physics world is rebuilt rather than the poses reset: Bullet keeps contact manifolds,
        pair-cache and solver orderings that depend on the world's history, so a reset pose (or
        re-created bodies, or ``saveState``) still replays differently -- measured up to 9 cm apart
        after one push in a 10-block scene. A rebuilt world replays bit-identically.
        """
        c = self.client
        self._reset_physics()
        self._spawn(snap.state)
        self._sleep_static(snap.state)
        p.performCollisionDetection(physicsClientId=c)

    def _sleep_static(self, state: np.ndarray) -> None:
        # Static blocks sleep until something touches them: Bullet skips sleeping-vs-static pairs, which
        # is most of a push's cost in a 10-block scene. Setting the state explicitly keeps it a function
        # of the snapshot alone (deterministic replay).
        c = self.client
        speed = np.linalg.norm(state[:, 7:10], axis=1)
        for b, v in zip(self.blocks, speed, strict=True):
            mode = p.ACTIVATION_STATE_SLEEP if v < self.config.static_speed else p.ACTIVATION_STATE_WAKE_UP
            p.changeDynamics(b.body, -1, activationState=mode, physicsClientId=c)

    def placed_blocks(self) -> list[PlacedBlock]:
        c = self.client
        out = []
        for k, b in enumerate(self.blocks):
            pos, quat = p.getBasePositionAndOrientation(b.body, physicsClientId=c)
            rot = np.array(p.getMatrixFromQuaternion(quat)).reshape(3, 3)
            out.append(PlacedBlock(b.shape, k + 1, np.array(pos), rot, b.rgb))
        return out

    def observe(self) -> Observation:
        """Top-down colour/height/seg images by rasterising the blocks (the fast path)."""
        return rasterise(self.placed_blocks(), target_label=self.target_index + 1, workspace=self.workspace)

    def positions(self) -> np.ndarray:
        """``[n, 3]`` block positions, metres, world."""
        c = self.client
        return np.array([p.getBasePositionAndOrientation(b, physicsClientId=c)[0] for b in self.bodies]).reshape(-1, 3)

    def outside(self, snapshot: Snapshot | None = None) -> tuple[int, ...]:
        """Indices of blocks whose centre is outside the workspace square, now or in ``snapshot``."""
        pos = self.positions() if snapshot is None else snapshot.positions()
        inside = self.workspace.contains_xy(pos[:, :2])
        return tuple(int(i) for i in np.flatnonzero(~np.atleast_1d(inside)))

    def blown_up(self) -> bool:
        """True when a block has a non-finite pose, flew away, sank through the table or flew up."""
        pos = self.positions()
        if not np.isfinite(pos).all():
            return True
        cx, cy = self.workspace.center
        far = np.hypot(pos[:, 0] - cx, pos[:, 1] - cy) > self.config.blowup_distance
        return bool(far.any() or (pos[:, 2] < -self.config.blowup_depth).any()
                    or (pos[:, 2] > self.config.blowup_height).any())

    # --- physics --------------------------------------------------------------------------------
    def step(self, n: int = 1) -> None:
        for _ in range(n):
            p.stepSimulation(physicsClientId=self.client)
        self.steps += n

    def settle(self, max_steps: int | None = None) -> int:
        """Step until every block is slower than ``static_speed`` (checked every few steps) or
        ``max_steps`` pass. Returns the steps taken."""
        limit = self.config.settle_steps if max_steps is None else max_steps
        every = self.config.settle_check_every
        taken = 0
        while taken < limit:
            self.step(every)
            taken += every
            if self._static():
                break
        return taken

    def _static(self) -> bool:
        c = self.client
        thr2 = self.config.static_speed ** 2
        for b in self.bodies:
            v = p.getBaseVelocity(b, physicsClientId=c)[0]
            if v[0] * v[0] + v[1] * v[1] + v[2] * v[2] > thr2:
                return False
        return True

    def close(self) -> None:
        """Disconnect the client and remove the mesh folder this world wrote; idempotent."""
        if self.client >= 0:
            p.disconnect(physicsClientId=self.client)
            self.client = -1
        if self._asset_dir is not None:
            shutil.rmtree(self._asset_dir, ignore_errors=True)
            self._asset_dir = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


__all__ = ["World", "Snapshot", "Scene", "FLOOR_Z"]
