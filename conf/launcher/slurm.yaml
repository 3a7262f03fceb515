# @package _global_
# Multirun jobs as a SLURM job array (hydra-submitit-launcher): select with +launcher=slurm, e.g.
#   python -m pipelines.evaluate -m +launcher=slurm hydra.launcher.partition=<p> \
#       planner=mcts,more planner.budget=10,20,50 cases=hard trials=5 record=none
# One job per sweep point, each one core of a node (evaluation times stay one-trial-at-a-time
# figures when a job has its node's core to itself). Logs and pickles under ${hydra.sweep.dir}/.submitit.
# For a collection on a SLURM allocation, start a Ray cluster in the job and use executor=ray ray=cluster.
defaults:
  - override /hydra/launcher: submitit_slurm

hydra:
  launcher:
    timeout_min: 240
    cpus_per_task: 1
    mem_gb: 4
    tasks_per_node: 1
    nodes: 1
    partition: null   # your cluster's partition
    array_parallelism: 64
    setup: null       # e.g. ["source .venv/bin/activate"]
