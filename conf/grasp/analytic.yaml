# Analytic graspability (more/world/analytic_grasp.py): the GPN's post-checks without a network.
_target_: more.world.analytic_grasp.AnalyticGrasp
config:
  _target_: more.world.analytic_grasp.AnalyticGraspConfig
  finger_inner: 19
  finger_outer: 31
  finger_half_width: 5
  window_half_rows: 6
  window_half_cols: 17
  clearance_px: 4
  centre_radius: 2.0
  friction_slope: 0.3
