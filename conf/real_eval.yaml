# The robot stage (pipelines/real_eval.py): a planner through a robot (robot=sim_real | ur5e),
# planning on perceived poses; episodes.csv, summary.csv (plan_s = planning only), perception.csv.
defaults:
  - sim: default
  - episode: default    # action cap, grasp threshold
  - grasp@grasp.execution: analytic
  - grasp@grasp.planning: analytic
  - planner: more
  - cases: hard
  - robot: sim_real
  - _self_

trials: 1
limit: 6              # the paper's robot evaluation: six hard cases
seed: 0
record: first
perception:
  _target_: more.robot.perception.PerceptionConfig
  margin: 0.06
  min_height: 0.02
  top_height: 0.035
  gain: [0.6, 1.1]
  max_color_distance: 30.0
  yaw_step: 0.17453292519943295   # 10 deg
  min_area: 100
  outside_weight: 1.0
  min_fit: 0.6
  single_fit: 0.85
  peaks: 3
  branch: 3
  branch_levels: 2
  block_cost: 40.0
  edge_weight: 1.0
out: runs/real_eval/${cases.suite}/${planner.name}-${planner.budget}
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries
resume: true          # false: start afresh (an old resume log of other settings is moved aside, never mixed)

hydra:
  run:
    dir: ${out}/.hydra-run
  sweep:
    dir: runs/real_eval/.multirun
    subdir: ${hydra.job.num}
  job:
    chdir: false
