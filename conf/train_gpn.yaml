# Training of the grasp network (pipelines/train_gpn.py).
defaults:
  - model: gpn_fast
  - train: gpn
  - _self_

data: runs/grasp_data
out: runs/train_gpn

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
