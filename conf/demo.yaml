# The demo (pipelines/demo.py), the main job of `make demo`: one recorded MCTS episode.
defaults:
  - sim: default
  - episode: default    # action cap, grasp threshold
  - grasp@grasp.execution: analytic   # execute a grasp when its score > episode.grasp_threshold
  - grasp@grasp.planning: analytic    # terminal (graspable) states in planning: score > 1.0
  - planner: mcts
  - _self_

planner:
  budget: 10
seed: 0
case: null          # a case file; null = the first generated adversarial case of `seed`
record: true
out: runs/demo

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
