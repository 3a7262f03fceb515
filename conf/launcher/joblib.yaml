# @package _global_
# Multirun jobs in parallel on this machine (hydra-joblib-launcher): select with +launcher=joblib, e.g.
#   python -m pipelines.evaluate -m +launcher=joblib planner=mcts,more planner.budget=10,50 record=none
# (the same as `hydra/launcher=joblib hydra.launcher.n_jobs=2`). Each job is a whole run (its own
# worlds, its own out folder): give them different `out`s, and report no times measured this way.
defaults:
  - override /hydra/launcher: joblib

hydra:
  launcher:
    n_jobs: 2         # concurrent jobs (-1: one per core); each job is single-process (workers: 1)
    backend: loky     # separate processes: PyBullet and torch state are per process
    verbose: 0
