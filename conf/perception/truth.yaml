# Plan on the true objects (more/robot/scene.py TrueShapes): the simulated reality's hidden geometry
# and poses instead of the frame -- the upper bound of any perception (robot=sim_real only).
_target_: more.robot.scene.TrueShapes
