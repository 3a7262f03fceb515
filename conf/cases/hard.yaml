# The project's hard suite (stand-in for the paper's held-back 22 hard cases, Table I): tightly
# packed adversarial arrangements whose target no grasp frees at the start (more.world.suites).
suite: hard
_target_: more.world.suites.suite
kind: adversarial
n: 22
seed: 0
folder: runs/cases/generated-s${.seed}-a${.n}-e0   # shared with more.bench
