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
record: true        # true: write out/episode-000.rrd | live: also stream it to a running viewer (`make view`)
viewer: null        # record=live's viewer (null: rerun+http://127.0.0.1:9876/proxy)
out: runs/demo
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
