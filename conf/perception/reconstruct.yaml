# Perception without object models (more/robot/reconstruct.py): every object rebuilt from the frame as
# a prism (its region by colour and depth steps, its height from depth, its top outline as one convex
# polygon or 2-3 convex parts); the belief world plans on these prisms (Table IV).
_target_: more.robot.reconstruct.ReconstructionConfig
margin: 0.06
level: true              # level the calibrated camera on the bare table first
min_height: 0.012
top_height: 0.015
gain: [0.6, 1.1]
max_color_distance: 30.0
depth_edge: 0.008        # a height step above this separates two objects of one colour
min_area: 60             # cells (2 mm): 2.4 cm^2
erode: 2
top_band: 0.007
fine: 4
smooth: 0.001
top_fraction: 0.6
convex_solidity: 0.92    # a top at least this solid is one convex part; else it is cut into 2-3
min_defect: 0.002
part_cost: 0.02
max_parts: 3
max_vertices: 16
