# PPN training stage 1 (more/learning/ppn/train.py: PPNTrainConfig documents each field): from scratch.
# The paper's values except epochs (paper: 50), which the default profile scales to this CPU.
epochs: 5
batch_size: 8
lr: 1.0e-4
lr_min: 1.0e-8
optimizer: adam       # the reference: sgd (momentum 0.9, weight_decay 2e-5); see README
momentum: 0.9
weight_decay: 2.0e-5
beta: 0.8
init: null
val_every: 4          # every 4th arrangement (by name) is held out, with all its switches
data_ratio: 1.0       # keep every round(1/ratio)-th training arrangement (ablation)
mirror: true          # flip half the records across the push axis (not in the reference; README)
seed: 0
threads: 0
channels_last: true  # see PPNTrainConfig: a oneDNN crash some narrow custom nets hit
validate_epochs: 3    # held-out metrics after every k-th epoch and the last (0: the last only; ~5 s each here)
device: ${oc.select:device,auto}   # the root config's device: auto (CUDA when present) | cpu | cuda
