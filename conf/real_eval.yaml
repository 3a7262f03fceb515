# The robot stage (pipelines/real_eval.py): a planner through a robot (robot=sim_real | ur5e),
# planning on perceived poses; episodes.csv, summary.csv (plan_s = planning only), perception.csv.
# The defaults are the profile's (conf/profile/default.yaml): its grasp evaluators, episode rules and
# real_eval section, as dvc.yaml's real_eval@* stages pass them; a hand run writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_: real_eval.trials, grasp.execution, episode ...)
  - sim: default
  - grasp@grasp.execution: ${evaluators/execution}   # the profile's (grasp.execution)
  - grasp@grasp.planning: ${evaluators/planning}     # the profile's (grasp.planning)
  - planner: more
  - cases: hard         # the profile's real_eval.suite (tests/test_pipeline.py checks they agree)
  - robot: sim_real
  - perception: library   # library (the six block models) | reconstruct (prisms from the frame) | truth (sim_real's hidden truth)
  - _self_

trials: ${real_eval.trials}
limit: ${real_eval.cases}   # the paper's robot evaluation: six hard cases
seed: 0
record: ${real_eval.record}   # first (trial of each case) | all | none
out: runs/manual/real_eval/${cases.suite}/${planner.name}-${planner.budget}   # hand runs; the stages: runs/real_eval/ (runs/novel/<perception>/)
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries
resume: true          # false: start afresh (an old resume log of other settings is moved aside, never mixed)

hydra:
  run:
    dir: ${out}/.hydra-run
  sweep:
    dir: runs/manual/real_eval/.multirun
    subdir: ${hydra.job.num}
  job:
    chdir: false
