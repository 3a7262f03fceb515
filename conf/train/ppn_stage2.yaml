# PPN training stage 2: fine-tunes stage 1's weights with a larger batch and a lower lr.
# The paper's values except epochs (paper: 20).
defaults:
  - ppn_stage1
  - _self_
epochs: 2
batch_size: 28
node_batch: 11        # ~28 child records of the per-state network's tree nodes
lr: 1.0e-5
init: runs/train_ppn/stage1/model.pt
