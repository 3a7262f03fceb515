# @package _global_
# PPN training stage 1 under the profile (conf/train_ppn.yaml selects the file named as its `train`
# choice): the profile's epochs (params train_ppn.*) over conf/train/ppn_stage1.yaml's.
train:
  epochs: ${train_ppn.stage1_epochs}
  validate_epochs: ${train_ppn.stage1_validate_epochs}
stage: stage1         # names the default out folder
