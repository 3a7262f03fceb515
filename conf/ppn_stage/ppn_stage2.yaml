# @package _global_
# PPN training stage 2 under the profile (conf/train_ppn.yaml selects the file named as its `train`
# choice): the profile's epochs (params train_ppn.stage2_epochs) over conf/train/ppn_stage2.yaml's.
train:
  epochs: ${train_ppn.stage2_epochs}
stage: stage2         # names the default out folder
