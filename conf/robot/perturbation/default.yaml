# How the simulated reality departs from the model (more.robot.sim_real.Perturbation); per trial.
_target_: more.robot.sim_real.Perturbation
friction: 0.1           # relative spread: each block's friction x U(0.9, 1.1)
mass: 0.2               # each block's mass x U(0.8, 1.2)
size: 0.0015            # each footprint axis +- U(1.5 mm)
camera_position: 0.001  # true camera position = calibrated + N(0, 1 mm) per axis
camera_rotation: 0.0017453292519943296   # ... and rotated by N(0, 0.1 deg) about each axis
rgb_std: 3.0            # RealSense-like noise (docs/REFERENCE.md §4)
depth_std: 0.003
