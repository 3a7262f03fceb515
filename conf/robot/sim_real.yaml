# The simulated reality (more/robot/sim_real.py): a separate PyBullet world with perturbed blocks and
# a miscalibrated, noisy RealSense D455, observed only through its frames.
defaults:
  - perturbation: default   # robot/perturbation=none: reality = the model, noiseless camera
  - _self_

_target_: more.robot.sim_real.SimRealRobot
# camera: the calibrated camera, more.world.camera.REALSENSE_D455 (docs/REFERENCE.md §4) unless given
envelope:
  _target_: more.robot.safety.SafetyEnvelope
  x: [0.17, 0.83]        # workspace x 0.276..0.724 plus a push length and 1 cm: a push may end past the edge
  y: [-0.33, 0.33]
  z: [0.002, 0.30]
  max_push: 0.12
  max_speed: 0.25
  max_acceleration: 1.2
  push_z: 0.01
sim: ${sim}              # the hidden world's physics: the run's simulation settings
