# Training of the grasp network (pipelines/train_gpn.py). The epochs are the profile's
# (conf/profile/default.yaml, train_gpn.epochs), as dvc.yaml's train_gpn stage passes them; a hand run
# writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_)
  - model: gpn_fast
  - train: gpn
  - _self_

train:
  epochs: ${train_gpn.epochs}
data: runs/grasp_data   # the collect_grasp stage's data
out: runs/manual/train_gpn   # hand runs; the stage: runs/train_gpn
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
