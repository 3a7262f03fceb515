# @package _global_
# The embedded profile: the whole pipeline on a 2-core CPU without a GPU in <= 30 minutes
# (`make demo`), every table and figure, small numbers. Keys mirror dvc.yaml's stages.
profile_name: default
collect_grasp:
  scenes: 24            # random scenes of 10 blocks, 40 grasps each (the entry point's default: 120)
train_gpn:
  epochs: 12
gpn_eval:
  scenes: 10            # held-out scenes of the grasp-evaluator comparison (seed 1000)
collect_push:
  arrangements: 30      # seeded training arrangements (more.scenes.training_suite)
  switches: "[0,1,2,3,4]"   # object k made the target (a Hydra list, passed as text)
  trials: 1
  budget: 300           # N_max per decision while collecting (reference-facts §8)
  workers: 2
train_ppn:
  model: ppn_fast
  stage1_epochs: 4      # paper: 50
  stage2_epochs: 1      # paper: 20
evaluate:
  suites: [hard, simple]   # conf/cases/<suite>.yaml
  budgets: [10, 50]        # MCTS-N and MORE-N (full, paper: 10, 20, 50); the PPN searches nothing
  trials: 1             # paper: 5 (profile=full)
  limit: 0              # first N cases of each suite (0: all)
ablate:
  suite: hard
  fractions: [0.25]     # PPNs trained on these shares of the training arrangements (1.0: the main one)
  budgets: [10]         # the main evaluation has MORE (all data) and MCTS at every budget
  depths: [3]           # MORE with this many pushes per branch besides the default 2
  depth_budgets: [10]   # ... at these budgets
  trials: 1
real_eval:              # the robot stage (robot=sim_real): MORE-10, MCTS-10, PPN
  suite: hard
  cases: 6              # the paper's robot evaluation: six cases
  trials: 1             # paper: 3 per case
demo:
  budget: 10
