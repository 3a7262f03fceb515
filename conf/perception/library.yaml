# Perception by the block library (more/robot/perception.py): every colour region explained by the
# six known footprints; the belief world loads those shapes at the fitted poses (Table III).
_target_: more.robot.perception.PerceptionConfig
margin: 0.06
min_height: 0.02
top_height: 0.035
gain: [0.6, 1.1]
max_color_distance: 30.0
yaw_step: 0.17453292519943295   # 10 deg
min_area: 100
outside_weight: 1.0
min_fit: 0.6
single_fit: 0.85
peaks: 3
branch: 3
branch_levels: 2
block_cost: 40.0
edge_weight: 1.0
