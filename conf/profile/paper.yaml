# @package _global_
# The paper's scale, for a GPU box or a cluster: the paper's network, 63 arrangements x 5 target
# switches x 5 trials of 300-iteration MCTS, 50 + 20 epochs, 5 trials on every test case.
defaults:
  - default
  - override /ppn_model: ppn_paper   # train_ppn.model: the paper's push network
  - _self_
profile_name: paper
collect_grasp:
  scenes: 120
train_gpn:
  epochs: 30
gpn_eval:
  scenes: 60
  post_checks: "[none,reference,stable]"
collect_push:
  arrangements: 63
  trials: 5
  workers: 8
train_ppn:
  stage1_epochs: 50
  stage1_validate_epochs: 3
  stage2_epochs: 20
evaluate:
  budgets: [10, 20, 50]
  trials: 5
ablate:
  grasps:
    - {execution: analytic, planning: analytic}
    - {execution: gpn_checked, planning: analytic}
  fractions: [0.25, 0.5]
  budgets: [10, 20, 50]
  trials: 5
  depths: [3]
  depth_budgets: [10, 20, 50]
real_eval:
  trials: 5
lifelong:               # three rounds of 21 new arrangements (a third of round 0's 63) x 5 switches x 5 trials
  arrangements: 21
  switches: "[0,1,2,3,4]"
  trials: 5
  workers: 8
  epochs: 5
  eval_trials: 5
  rounds:
    "1": {prev: runs/train_ppn/stage2, data: "[runs/push_data]", last_data: runs/push_data}
    "2": {prev: runs/lifelong/round-1/ppn, data: "[runs/push_data,runs/lifelong/round-1/data]",
        last_data: runs/lifelong/round-1/data}
    "3": {prev: runs/lifelong/round-2/ppn, data: "[runs/push_data,runs/lifelong/round-1/data,runs/lifelong/round-2/data]",
        last_data: runs/lifelong/round-2/data}
  last: 3
