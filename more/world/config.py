"""Physical and procedural parameters of the simulated world (conf/sim/default.yaml mirrors them)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings. Sources: docs/REFERENCE.md §1 (physics), §5 (gripper), docs/DESIGN.md §3 (choices).

    Attributes:
        gui: open the PyBullet GUI instead of DIRECT.
        visuals: give the blocks coloured visual shapes, for camera rendering (``more.world.camera``)
            and the GUI. Off in planning worlds: visual meshes make every restore 2x dearer, and
            the heightmap is rasterised from geometry anyway.
        time_step: physics step, seconds. 1/240: larger steps penetrate or never settle (docs/DESIGN.md §3).
        solver_iterations: 10 deviates < 1 mm mean from the reference's 50 (docs/DESIGN.md §3) at 1/5 the cost.
        object_mass: kg. object_friction / rolling / spinning: PyBullet friction coefficients.
        table_friction, table_restitution, table_damping: of the collision floor.
        pad_friction: finger pads' lateral friction; pad_spinning: spinning friction while grasping.
        gripper_force: max force of the fixed constraint that drives the floating gripper, newtons.
        finger_force: max force of each finger joint, newtons.
        push_z: height of the pad bottoms during a push, metres above the table (§5: ~1 cm).
        push_speed: gripper speed along a push, m/s (quasi-static; the reference's planar leg is slower).
        move_speed: gripper speed for grasp descents and lifts, m/s.
        grasp_depth: the grasp closes this far below the surface at the grasp pixel, metres (§5).
        lift_height: pad-bottom height the grasp lifts to, metres above the table.
        grasp_success_height: the target counts as held when its centre is this high, metres, between
            both pads.
        grasp_squeeze: during a lift the pads are driven this far inside their measured gap, metres
            (a force-limited gripper holds what it stopped on; driven to fully closed, the pads shot
            slipping blocks out of the workspace).
        release: how a failed lift puts down a block the pads still touch: ``open`` (open in place,
            let it fall) or ``lower`` (carry it back to the grasp height first).
        release_steps: at most this many steps letting a released block come to rest.
        guard_force: contact force on the gripper that stops a grasp descent, newtons (force guard).
        static_speed: every object slower than this (m/s) counts as static (§1).
        settle_steps: at most this many steps waiting for static after an action (a step count, never
            wall clock).
        settle_check_every: test the static condition every this many steps.
        load_settle_steps: at most this many steps settling a freshly loaded case.
        blowup_distance: an object farther than this from the workspace centre (m, in x/y), below
            ``-blowup_depth`` or above ``blowup_height`` after an action is a simulator blow-up.
    """

    gui: bool = False
    visuals: bool = False
    time_step: float = 1.0 / 240.0
    solver_iterations: int = 10
    object_mass: float = 0.1
    object_friction: float = 0.5
    object_rolling_friction: float = 0.001
    object_spinning_friction: float = 0.001
    table_friction: float = 1.1
    table_restitution: float = 0.5
    table_damping: float = 0.5
    pad_friction: float = 0.9
    pad_spinning: float = 0.1
    gripper_force: float = 50.0
    finger_force: float = 20.0
    push_z: float = 0.01
    push_speed: float = 0.2
    move_speed: float = 0.25
    grasp_depth: float = 0.04
    lift_height: float = 0.2
    grasp_success_height: float = 0.1
    grasp_squeeze: float = 0.005
    release: str = "open"
    release_steps: int = 240
    guard_force: float = 30.0
    static_speed: float = 5e-3
    settle_steps: int = 240
    settle_check_every: int = 4
    load_settle_steps: int = 480
    blowup_distance: float = 1.0
    blowup_depth: float = 0.02
    blowup_height: float = 0.5

    def __post_init__(self) -> None:
        if self.release not in ("open", "lower"):
            raise ValueError(f"sim.release must be 'open' or 'lower', got {self.release!r}")
