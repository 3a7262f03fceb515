# Novel objects (more/world/novel.py): tightly packed scenes of prisms outside the six block shapes
# (random convex polygons, L, T and notched bars, cylinders and ellipses), filtered like the hard suite
# (the target needs a push first); each case file declares its shapes (`shape` lines, docs/DESIGN.md §4).
suite: novel_hard
_target_: more.world.novel.novel_suite
n: 22
seed: 0
folder: runs/cases/novel-s${.seed}-n${.n}
