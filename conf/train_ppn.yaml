# Training of the push network (pipelines/train_ppn.py), one stage per run:
#   python -m pipelines.train_ppn                     # stage 1 -> runs/manual/train_ppn/stage1
#   python -m pipelines.train_ppn train=ppn_stage2    # stage 2 (from the pipeline's stage 1) -> runs/manual/train_ppn/stage2
# The network and epochs are the profile's (conf/profile/default.yaml, train_ppn.*), as dvc.yaml's
# train_ppn_stage1/2 stages pass them; a hand run writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_)
  - model: ${ppn_model}   # the profile's push network (train_ppn.model)
  - train: ppn_stage1
  - ppn_stage: ${train}   # the profile's epochs for this stage (conf/ppn_stage/<train>.yaml)
  - _self_

data: runs/push_data   # a dataset folder, or a list of folders trained on as one union
out: runs/manual/train_ppn/${stage}   # hand runs; the stages: runs/train_ppn/stage{1,2}
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
