# The project's easy suite (stand-in for the paper's 10 simple cases): 3-6 loosely placed blocks.
defaults:
  - generated
  - _self_

adversarial: 0
easy: 10
