# The ablation table (pipelines/ablate.py): MCTS and MORE of the main evaluation next to MORE with
# PPNs trained on data fractions and MORE at other depths (more/evaluation/results.py: ablation_table).
# The main evaluation's grasp evaluators (grasp.execution, grasp.planning: names) and suite are the
# profile's (conf/profile/default.yaml), as dvc.yaml's ablate stage passes them; a hand run writes
# under runs/manual/.
main_runs: runs/evaluate/${ablate.suite}   # the main evaluation of the ablation's suite
ablate_runs: runs/ablate       # data-<fraction>/ and depth-<d>/ runs
ppn: runs/train_ppn/stage2     # the main PPN (its training record count)
out: runs/manual/ablation.csv  # hand runs; the stage: runs/ablation.csv
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

defaults:
  - profile: default    # the pipeline's settings (package _global_: grasp, ablate.suite ...)
  - override hydra/job_logging: stdout   # run.dir is the project root: no ablate.log there
  - _self_

hydra:
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false
