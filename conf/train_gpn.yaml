# Training of the grasp network (pipelines/train_gpn.py).
defaults:
  - model: gpn_fast
  - train: gpn
  - _self_

data: runs/grasp_data
out: runs/train_gpn
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
