# The project's simple suite (stand-in for the paper's 10 simple cases, Table II): 3-6 loosely
# placed blocks.
_target_: more.scenes.suite
kind: easy
n: 10
seed: 0
folder: runs/cases/generated-s${.seed}-a0-e${.n}
