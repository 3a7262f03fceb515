# Novel objects (more/world/novel.py): tightly packed scenes of prisms outside the six block shapes
# (random convex polygons, L, T and notched bars, cylinders and ellipses), 8-10 per case, odd cases' targets
# by the table's edge, filtered so that no single push frees the target (more.world.suites.two_push_filter);
# each case file declares its shapes (`shape` lines, docs/DESIGN.md §4).
suite: novel_hard
_target_: more.world.novel.novel_suite
n: 22
seed: 0
folder: runs/cases/novel-s${.seed}-n${.n}
