# The ablation table (pipelines/ablate.py): MCTS and MORE of the main evaluation next to MORE with
# PPNs trained on data fractions and MORE at other depths (more/evaluation/results.py: ablation_table).
evaluate: runs/evaluate/hard   # the main evaluation of the ablation's suite
ablate: runs/ablate            # data-<fraction>/ and depth-<d>/ runs
ppn: runs/train_ppn/stage2     # the main PPN (its training record count)
grasp:                         # the main evaluation's grasp evaluators (params grasp)
  execution: analytic
  planning: analytic
out: runs/ablation.csv
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

defaults:
  - override hydra/job_logging: stdout   # run.dir is the project root: no ablate.log there
  - _self_

hydra:
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false
