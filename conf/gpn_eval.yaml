# Held-out comparison of grasp evaluators (pipelines/gpn_eval.py, more/evaluation/gpn_eval.py): on
# scenes the grasp data never saw, each evaluator's top grasp is executed from the same snapshot.
defaults:
  - sim: default
  - grasp@analytic: analytic
  - grasp@gpn: gpn              # the trained network, once per post_checks mode below
  - _self_

gpn:
  model_dir: runs/train_gpn     # a train_gpn output folder; without its model.pt only the analytic evaluator runs
post_checks: [none, reference, stable]
scenes: 60
seed: 1000                      # scene seed (the grasp data uses 0)
targets: 3                      # objects per scene made the target in turn
out: runs/gpn_eval
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
