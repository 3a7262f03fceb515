# @package train_ppn
# The profile's push network by name (params train_ppn.model): conf/train_ppn.yaml's model default
# (conf/model/ppn_state.yaml), `model=ppn_state` in dvc.yaml's training commands.
model: ppn_state
