# UR5e + Robotiq 2F-85 + RealSense D455 backend (more/robot/ur5e.py documents every field and frame).
# dry_run is true by default so nobody moves an arm by accident: commands are only recorded/printed.
# Real arm:  robot.dry_run=false robot.host=<ip> robot.calibration=<file>
# (calibration: an absolute path to a hand-eye file like conf/robot/calibration_example.yaml).
_target_: more.robot.ur5e.UR5eRobot
dry_run: true
echo: false                # print one line per command
calibration: null          # null: the nominal D455 pose, 0.7 m above (0.5, 0) looking down
host: 192.168.1.10         # robot controller IP (RTDE and the Robotiq URCap socket)
gripper_port: 63352
serial: null               # RealSense serial; null: the first camera found
speed: 0.2                 # transit, m/s
push_speed: 0.02           # planar push leg, m/s
grasp_speed: 0.02          # final descents (push contact, grasp), m/s
acceleration: 0.5          # m/s^2
joint_speed: 0.6           # home / drop joint moves, rad/s (at most 1.05)
joint_acceleration: 0.8    # rad/s^2 (at most 1.4)
tcp_offset: 0.1625         # flange -> fingertip centre along tool z, m
yaw_offset: 0.0            # closing axis angle in the tool x-y plane, rad (0: tool x, 1.5708: tool y)
approach_height: 0.2       # above the push start / grasp point, m
push_clearance: 0.05       # slow-down height above the push start / end, m
guard_force: 40.0          # wrist |F| + |M| sum (N, N m) that stops a descent or push
gripper_force: 100         # Robotiq 0-255
gripper_fast: 255          # Robotiq speed 0-255: push close, grasp pre-open
gripper_slow: 64           # grasp close and release
holding_max_position: 215  # holding needs GET OBJ in (1, 2) and GET POS <= this (empty close ~227)
home_joints: [0.0, -2.513274, 1.570796, -0.628319, -1.570796, 0.0]     # rad; teach on the pendant
drop_joints: [3.141593, -1.570796, 1.570796, -1.570796, -1.570796, 0.0]  # rad; off the table (x < 0)
dry_run_holding: false     # what grasp() returns in a dry run
confirm: true              # real reset(): wait for Enter after printing the layout
envelope:
  _target_: more.robot.safety.SafetyEnvelope
  x: [0.17, 0.83]        # workspace plus a push length and 1 cm: a push may end past the edge
  y: [-0.33, 0.33]
  z: [0.002, 0.30]
  max_push: 0.12
  max_speed: 0.25
  max_acceleration: 1.2
  push_z: 0.01
