# @package _global_
# Every stage on a few seconds of data: the whole pipeline end to end in CI (a few minutes), with the
# default profile's grasp evaluators (gpn_checked executing and planning) in every evaluation, as the
# report's rows have them.
defaults:
  - default
  - _self_
profile_name: tiny
collect_grasp:
  scenes: 6             # with 10 epochs a GPN that scores grasps above 0.8 (held out: 9 of 12 targets,
                        # 78 % of those lifted; 3 scenes x 1 epoch scored none), for ~15 s more
train_gpn:
  epochs: 10
gpn_eval:
  scenes: 3
collect_push:
  arrangements: 4
  switches: "[0,1]"
  budget: 20
train_ppn:
  stage1_epochs: 1
  stage2_epochs: 1
episode:
  max_actions: 5        # an episode the GPN never lets grasp ends after 5 actions, not 15
evaluate:
  budgets: [3, 6]
  limit: 1             # one case per suite: every stage runs, on the least work
ablate:
  fractions: [0.5]
  budgets: [3]
  depths: [3]
  depth_budgets: [3]
  grasp_budget: 3
real_eval:
  cases: 1
novel:
  cases: 1
  runs:
    more-truth: {budget: 3}
    more-reconstruct: {budget: 3}
    more-library: {budget: 3}
lifelong:
  arrangements: 1
  switches: "[0,1]"
  budget: 10
  eval_budget: 3        # an evaluated budget (round 0's row)
  limit: 1
