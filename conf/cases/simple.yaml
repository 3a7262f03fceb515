# The project's simple suite (stand-in for the paper's 10 simple cases, Table II): the hard suite's
# tight packing with only 4-6 blocks, filtered the same way (the target needs a push first).
suite: simple
_target_: more.world.suites.suite
kind: simple
n: 10
seed: 0
folder: runs/cases/generated-s${.seed}-simple-n${.n}
