# The scripted demo episode (pipelines/demo.py): the main job of `make demo` until the planners land.
defaults:
  - sim: default
  - grasp: analytic
  - _self_

seed: 0
case: null          # a case file; null = the first generated adversarial case of `seed`
max_actions: 6
candidates: 8       # pushes tried in the planning world per step
record: true
out: runs/demo

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
