# Reality equal to the model and a noiseless, perfectly calibrated camera (perception still runs).
_target_: more.robot.sim_real.Perturbation
friction: 0.0
mass: 0.0
size: 0.0
camera_position: 0.0
camera_rotation: 0.0
rgb_std: 0.0
depth_std: 0.0
