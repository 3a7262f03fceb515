# Training of the grasp network (more/learning/gpn/train.py: TrainConfig documents each field).
epochs: 30
batch_size: 8
optimizer: adam       # the reference: sgd, lr 5e-5, momentum 0.9, weight_decay 2e-5 (see README)
lr: 1.0e-3
lr_min: 1.0e-5
weight_decay: 2.0e-5
momentum: 0.9
val_every: 7          # every 7th scene is held out
augment: true
beta: 1.0
unchecked_weight: 0.0   # labels the post-checks would zero: dropped (TrainConfig; docs/HISTORY.md §6)
seed: 0
threads: 0
validate_epochs: 5    # held-out metrics after every k-th epoch and the last (0: the last only; ~0.6 s each here)
device: ${oc.select:device,auto}   # the root config's device: auto (CUDA when present) | cpu | cuda
