# Hand-eye calibration for more.robot.calibration.load_calibration (metres; YAML or JSON).
# world_from_camera: 4x4, world = robot base frame (z up, table top z = 0), camera frame OpenCV
# (x right, y down, z forward). This example is the nominal D455 pose: 0.7 m above (0.5, 0), looking down,
# image columns along world +y, rows along world +x.
world_from_camera:
  - [0.0, 1.0, 0.0, 0.5]
  - [1.0, 0.0, 0.0, 0.0]
  - [0.0, 0.0, -1.0, 0.7]
  - [0.0, 0.0, 0.0, 1.0]
# Optional: calibrated colour intrinsics, pixels (omit to use the stream's).
intrinsics: {width: 1280, height: 720, fx: 634.72, fy: 634.118, cx: 644.216, cy: 368.458}
# Optional: metres per raw depth unit (omit to use the device's, 0.001 on a D455).
# depth_scale: 0.001
notes: nominal pose, not a measured calibration
