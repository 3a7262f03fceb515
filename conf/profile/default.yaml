# @package _global_
# The embedded profile: the whole pipeline on a 2-core CPU without a GPU, every table and figure, small
# numbers; budget: `make repro` in 30 minutes at reference speed (push_ms <= 32 ms; what it took, with the
# machine's speed: reports/repro/REPORT.md). Keys mirror dvc.yaml's stages.
# The one place of the pipeline's settings: params.yaml is this profile composed (conf/pipeline.yaml),
# dvc.yaml's commands pass its values on, and every entry point's config includes it too (`- profile:
# default`) and takes its defaults from it, so `python -m pipelines.evaluate planner=more planner.budget=10
# cases=hard` plays the report's MORE-10 row (`profile=tiny` on any entry point: the tiny profile's).
defaults:
  - /evaluators/execution: gpn_checked   # grasp.execution: execute a grasp when the trained GPN (post-checked)
                                         # scores it above 0.8 (conf/grasp/<name>.yaml; names in conf/evaluators/)
  - /evaluators/planning: gpn_checked    # grasp.planning: a search's terminal states, score above 1.0 (the choice
                                         # is measured: the report's grasp-evaluator table; docs/HISTORY.md §6)
  - /ppn_model: ppn_state                # train_ppn.model: the push network (conf/model/<name>.yaml)
  - /episode: default                    # episode: every played episode's rules (action cap, grasp threshold)
  - _self_
profile_name: default
collect_grasp:
  scenes: 120           # random scenes of 10 blocks, 40 grasps each, on 2 workers
train_gpn:
  epochs: 30
gpn_eval:
  scenes: 40            # held-out scenes of the grasp-evaluator comparison (seed 1000)
  post_checks: "[stable]"   # the GPN modes compared with analytic (a Hydra list as text; conf/gpn_eval.yaml)
collect_push:
  arrangements: 30      # seeded training arrangements (more.world.suites.training_suite)
  switches: "[0,1,2,3,4]"   # object k made the target (a Hydra list, passed as text)
  trials: 1
  budget: 300           # N_max per decision while collecting (docs/REFERENCE.md §8)
  workers: 2
train_ppn:
  stage1_epochs: 6      # paper: 50
  stage1_validate_epochs: 0   # stage 1's held-out metrics after its last epoch only (paper: every 3rd
                              # too, for the curve); ~11 s each here, the weights are the same
  stage2_epochs: 1      # paper: 20
evaluate:
  suites: [hard, simple]   # conf/cases/<suite>.yaml
  budgets: [10, 50]        # MCTS-N and MORE-N (full, paper: 10, 20, 50); the PPN searches nothing
  trials: 1             # paper: 5 (profile=full)
  limit: 0              # first N cases of each suite (0: all)
  workers: 1            # trials in parallel: keep 1 for reported times (more give the same rows, faster)
  record: none          # rerun recordings: none, so that no recorder shares the reported times (by hand:
                        # record=first | all | live)
ablate:
  suite: hard
  fractions: [0.25]     # PPNs trained on these shares of the training arrangements (1.0: the main one)
  budgets: [10]         # the main evaluation has MORE (all data) and MCTS at every budget
  depths: []            # MORE at other depths than 2 (not a paper ablation: full and paper add 3)
  depth_budgets: [10]   # ... at these budgets
  grasps:               # (execution, planning) grasp evaluators besides the main evaluation's (grasp);
    - {execution: analytic, planning: analytic}   # full and paper add the GPN executing, analytic planning
  grasp_budget: 50      # MCTS-N and MORE-N of the grasp ablation
  trials: 1
real_eval:              # the robot stage (robot=sim_real): MORE-10, MCTS-10, PPN
  suite: hard
  cases: 6              # the paper's robot evaluation: six cases
  trials: 1             # paper: 3 per case
  record: none
novel:                  # the robot stage on objects the planner has never seen (Table IV): the novel suite's
  suite: novel_hard     # first cases through robot=sim_real, each planner under three perceptions
  cases: 3
  trials: 1
  runs:                 # dvc.yaml's novel_eval@<key>: out runs/novel/<perception>/<planner>-<budget>
    more-truth: {planner: more, budget: 10, perception: truth, record: none}          # the true shapes: upper bound
    more-reconstruct: {planner: more, budget: 10, perception: reconstruct, record: first}   # prisms from the frame
    more-library: {planner: more, budget: 10, perception: library, record: none}      # the six-shape baseline
demo:
  budget: 10
lifelong:               # the interleaving loop after round 0 (collect_push + train_ppn): pipelines/lifelong.py
  arrangements: 8       # new training arrangements per round (after collect_push's), x switches x trials shards
  switches: "[0,1,2]"   # 24 shards: ~50 s of MORE-50 on 2 workers (the whole round ~2.5 min)
  trials: 1
  budget: 50            # MORE-N collecting (early stop after 50 iterations)
  workers: 2
  epochs: 1             # fine-tune epochs per round (stage-2 settings) on the union of every round's data
  eval_budget: 10       # MORE-N on the hard suite after each round (keep it in evaluate.budgets: round 0's row)
  limit: 0              # first N hard cases (0: all 22)
  eval_trials: 1
  rounds:               # dvc.yaml's lifelong@<round>: the previous PPN, the datasets so far (a Hydra list
                        # as text), the last of them (the stage's data dependency)
    "1": {prev: runs/train_ppn/stage2, data: "[runs/push_data]", last_data: runs/push_data}
  last: 1               # the last round (rounds.csv's rows: 0..last)
