# Simulation settings (more/world/config.py documents each; sources: docs/REFERENCE.md §1, §5, docs/DESIGN.md §3).
_target_: more.world.config.SimConfig
gui: false
visuals: false
time_step: 0.004166666666666667
solver_iterations: 10
object_mass: 0.1
object_friction: 0.5
object_rolling_friction: 0.001
object_spinning_friction: 0.001
table_friction: 1.1
table_restitution: 0.5
table_damping: 0.5
pad_friction: 0.9
pad_spinning: 0.1
gripper_force: 50.0
finger_force: 20.0
push_z: 0.01
push_speed: 0.2
move_speed: 0.25
grasp_depth: 0.04
lift_height: 0.2
grasp_success_height: 0.1
grasp_squeeze: 0.005       # pads held this far inside their measured gap while lifting (m)
release: open              # a failed lift's block still on the pads: open | lower
release_steps: 240
guard_force: 30.0
static_speed: 0.005
settle_steps: 240
settle_check_every: 4
load_settle_steps: 480
blowup_distance: 1.0
blowup_depth: 0.02
blowup_height: 0.5
