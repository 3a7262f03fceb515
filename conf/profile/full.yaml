# @package _global_
# The default profile's data and networks, evaluated as the paper does: 5 trials per case for every
# method, budget and ablation cell (on a 2-core CPU the 5-trial hard-suite runs of MCTS-10/50,
# MORE-10/50 and the PPN alone take ~18 min).
defaults:
  - default
  - _self_
profile_name: full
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
novel:                  # every novel hard case, MORE-10, MCTS-10 and the PPN under each perception
  cases: 22
  trials: 3
  runs:
    mcts-truth: {planner: mcts, budget: 10, perception: truth, record: none}
    mcts-reconstruct: {planner: mcts, budget: 10, perception: reconstruct, record: none}
    mcts-library: {planner: mcts, budget: 10, perception: library, record: none}
    ppn-truth: {planner: ppn, budget: 0, perception: truth, record: none}
    ppn-reconstruct: {planner: ppn, budget: 0, perception: reconstruct, record: none}
    ppn-library: {planner: ppn, budget: 0, perception: library, record: none}
lifelong:               # three rounds, each evaluated with 5 trials
  eval_trials: 5
  rounds:
    "1": {prev: runs/train_ppn/stage2, data: "[runs/push_data]", last_data: runs/push_data}
    "2": {prev: runs/lifelong/round-1/ppn, data: "[runs/push_data,runs/lifelong/round-1/data]",
        last_data: runs/lifelong/round-1/data}
    "3": {prev: runs/lifelong/round-2/ppn, data: "[runs/push_data,runs/lifelong/round-1/data,runs/lifelong/round-2/data]",
        last_data: runs/lifelong/round-2/data}
  last: 3
