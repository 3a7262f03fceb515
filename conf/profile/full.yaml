# @package _global_
# The default profile's data and networks, evaluated as the paper does: 5 trials per case for every
# method, budget and ablation cell (about 1.5 h on a 2-core CPU).
defaults:
  - default
  - _self_
profile_name: full
evaluate:
  trials: 5
ablate:
  budgets: [10, 20, 50]
  trials: 5
