# The demo (pipelines/demo.py): one recorded MCTS (or MORE) episode; `make demo` plays two of them.
# The defaults are the profile's (conf/profile/default.yaml): its grasp evaluators, episode rules and
# demo.budget, as dvc.yaml's demo@* stages pass them; a hand run writes under runs/manual/demo/.
defaults:
  - profile: default    # the pipeline's settings (package _global_: demo.budget, grasp.execution, episode ...)
  - sim: default
  - grasp@grasp.execution: ${evaluators/execution}   # the profile's: execute a grasp when its score > episode.grasp_threshold
  - grasp@grasp.planning: ${evaluators/planning}     # the profile's: terminal (graspable) states in planning, score > 1.0
  - planner: mcts
  - _self_

planner:
  budget: ${demo.budget}
seed: 0
case: null          # a case file; null = the first generated adversarial case of `seed`
record: true        # true: write out/episode-000.rrd | live: also stream it to a running viewer (`make view`)
viewer: null        # record=live's viewer (null: rerun+http://127.0.0.1:9876/proxy)
out: runs/manual/demo/${planner.name}   # hand runs; the stages: runs/demo/<planner>
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
