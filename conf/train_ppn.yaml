# Training of the push network (pipelines/train_ppn.py), one stage per run:
#   python -m pipelines.train_ppn                 # stage 1 -> runs/train_ppn/stage1
#   python -m pipelines.train_ppn train=ppn_stage2 out=runs/train_ppn/stage2
defaults:
  - model: ppn_state
  - train: ppn_stage1
  - _self_

data: runs/push_data   # a dataset folder, or a list of folders trained on as one union
out: runs/train_ppn/stage1
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
