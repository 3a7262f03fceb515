# @package _global_
# The paper's claim on the default profile's data and networks (issue 17): the ten main evaluations
# (MCTS-10/50, MORE-10/50 and the PPN alone on both suites) at 5 trials, everything else as the
# default profile. `make claim` runs it from this workspace's outputs (`make repro` first), so DVC
# reruns only the evaluations and the tables that read them (its time: README, "Profiles").
defaults:
  - default
  - _self_
profile_name: claim
evaluate:
  trials: 5
