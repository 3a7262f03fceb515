# @package _global_
# Every stage on a few seconds of data: the whole pipeline end to end in CI (a few minutes).
defaults:
  - default
  - _self_
profile_name: tiny
collect_grasp:
  scenes: 3
train_gpn:
  epochs: 1
gpn_eval:
  scenes: 3
collect_push:
  arrangements: 4
  switches: "[0,1]"
  budget: 20
train_ppn:
  stage1_epochs: 1
  stage2_epochs: 1
grasp:                  # a 3-scene GPN scores nothing above 0.8: the analytic evaluator grasps
  execution: analytic
  planning: analytic
evaluate:
  budgets: [3, 6]
  limit: 1             # one case per suite: every stage runs, on the least work
ablate:
  fractions: [0.5]
  budgets: [3]
  depths: [3]
  depth_budgets: [3]
  grasps:
    - {execution: gpn_checked, planning: analytic}
  grasp_budget: 3
real_eval:
  cases: 1
lifelong:
  arrangements: 1
  switches: "[0,1]"
  budget: 10
  eval_budget: 3        # an evaluated budget (round 0's row)
  limit: 1
