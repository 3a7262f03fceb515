"""Physical and procedural parameters of the simulated world (conf/sim/default.yaml mirrors them)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class SimConfig:
    """Simulation settings. Sources: docs/REFERENCE.md §1 (physics), §5 (gripper), docs/DESIGN.md §3 (choices)."""

    gui: bool = False
    """Open the PyBullet GUI instead of DIRECT."""
    visuals: bool = False
    """Give the blocks coloured visual shapes, for camera rendering (``more.world.render``) and the GUI.
    Off in planning worlds: visual meshes make every restore 2x dearer, and the heightmap is rasterised
    from geometry anyway."""
    time_step: float = 1.0 / 240.0
    """Physics step, seconds. 1/240: larger steps penetrate or never settle (docs/DESIGN.md §3)."""
    solver_iterations: int = 10
    """Bullet's solver iterations per step: 10 deviates < 1 mm mean from the reference's 50
    (docs/DESIGN.md §3) at 1/5 the cost."""
    object_mass: float = 0.1
    """Mass of every block, kg."""
    object_friction: float = 0.5
    """Blocks' lateral friction coefficient (PyBullet)."""
    object_rolling_friction: float = 0.001
    """Blocks' rolling friction coefficient (PyBullet)."""
    object_spinning_friction: float = 0.001
    """Blocks' spinning friction coefficient (PyBullet)."""
    table_friction: float = 1.1
    """Lateral friction coefficient of the collision floor."""
    table_restitution: float = 0.5
    """Restitution of the collision floor."""
    table_damping: float = 0.5
    """Linear and angular damping of the collision floor."""
    pad_friction: float = 0.9
    """Finger pads' lateral friction coefficient."""
    pad_spinning: float = 0.1
    """Finger pads' spinning friction coefficient while grasping."""
    gripper_force: float = 50.0
    """Max force of the fixed constraint that drives the floating gripper, newtons."""
    finger_force: float = 20.0
    """Max force of each finger joint, newtons."""
    push_z: float = 0.01
    """Height of the pad bottoms during a push, metres above the table (§5: ~1 cm)."""
    push_speed: float = 0.2
    """Gripper speed along a push, m/s (quasi-static; the reference's planar leg is slower)."""
    move_speed: float = 0.25
    """Gripper speed for grasp descents and lifts, m/s."""
    grasp_depth: float = 0.04
    """The grasp closes this far below the surface at the grasp pixel, metres (§5)."""
    lift_height: float = 0.2
    """Pad-bottom height the grasp lifts to, metres above the table."""
    grasp_success_height: float = 0.1
    """The target counts as held when its centre is this high, metres, between both pads."""
    grasp_squeeze: float = 0.005
    """During a lift the pads are driven this far inside their measured gap, metres (a force-limited
    gripper holds what it stopped on; driven to fully closed, the pads shot slipping blocks out of the
    workspace)."""
    release: str = "open"
    """How a failed lift puts down a block the pads still touch: ``open`` (open in place, let it fall)
    or ``lower`` (carry it back to the grasp height first)."""
    release_steps: int = 240
    """At most this many steps letting a released block come to rest."""
    guard_force: float = 30.0
    """Contact force on the gripper that stops a grasp descent, newtons (force guard)."""
    static_speed: float = 5e-3
    """Every object slower than this, m/s, counts as static (§1)."""
    settle_steps: int = 240
    """At most this many steps waiting for static after an action (a step count, never wall clock)."""
    settle_check_every: int = 4
    """Test the static condition every this many steps."""
    load_settle_steps: int = 480
    """At most this many steps settling a freshly loaded case."""
    blowup_distance: float = 1.0
    """An object farther than this from the workspace centre (metres, in x/y) after an action is a
    simulator blow-up."""
    blowup_depth: float = 0.02
    """An object lower than ``-blowup_depth`` (metres) after an action is a simulator blow-up."""
    blowup_height: float = 0.5
    """An object higher than this (metres) after an action is a simulator blow-up."""

    def __post_init__(self) -> None:
        if self.release not in ("open", "lower"):
            raise ValueError(f"sim.release must be 'open' or 'lower', got {self.release!r}")
