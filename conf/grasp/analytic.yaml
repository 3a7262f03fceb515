# Analytic graspability (more/grasp/analytic.py): the GPN's post-checks without a network.
_target_: more.grasp.analytic.AnalyticGrasp
config:
  _target_: more.grasp.analytic.AnalyticGraspConfig
  finger_inner: 19
  finger_outer: 31
  finger_half_width: 5
  window_half_rows: 6
  window_half_cols: 17
  clearance_px: 4
  centre_radius: 2.0
  friction_slope: 0.3
