grasp:
  execution: gpn_checked
  planning: gpn_checked
train_ppn:
  model: ppn_state
  stage1_epochs: 6
  stage1_validate_epochs: 0
  stage2_epochs: 1
episode:
  _target_: more.evaluation.episode.EpisodeConfig
  max_actions: 15
  grasp_threshold: 0.8
  disagreement: push
profile_name: default
collect_grasp:
  scenes: 120
train_gpn:
  epochs: 30
gpn_eval:
  scenes: 40
  post_checks: '[stable]'
collect_push:
  arrangements: 30
  switches: '[0,1,2,3,4]'
  trials: 1
  budget: 300
  workers: 2
evaluate:
  suites:
  - hard
  - simple
  budgets:
  - 10
  - 50
  trials: 1
  limit: 0
  workers: 1
  record: none
ablate:
  suite: hard
  fractions:
  - 0.25
  budgets:
  - 10
  depths: []
  depth_budgets:
  - 10
  grasps:
  - execution: analytic
    planning: analytic
  grasp_budget: 50
  trials: 1
real_eval:
  suite: hard
  cases: 6
  trials: 1
  record: none
novel:
  suite: novel_hard
  cases: 3
  trials: 1
  runs:
    more-truth:
      planner: more
      budget: 10
      perception: truth
      record: none
    more-reconstruct:
      planner: more
      budget: 10
      perception: reconstruct
      record: first
    more-library:
      planner: more
      budget: 10
      perception: library
      record: none
demo:
  budget: 10
lifelong:
  arrangements: 8
  switches: '[0,1,2]'
  trials: 1
  budget: 50
  workers: 2
  epochs: 1
  eval_budget: 10
  limit: 0
  eval_trials: 1
  rounds:
    '1':
      prev: runs/train_ppn/stage2
      data: '[runs/push_data]'
      last_data: runs/push_data
  last: 1
seed: 0
device: auto
executor: local
ray_address: local
