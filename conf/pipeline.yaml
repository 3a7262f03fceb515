# The DVC pipeline's parameters: params.yaml is this config composed by Hydra (DVC's Hydra
# composition, .dvc/config `hydra`), and dvc.yaml's stage commands pass its values to the stages'
# own Hydra entry points as overrides. So
#   dvc repro                              # the committed params.yaml: the default profile
#   dvc exp run -S profile=tiny            # recompose with another profile (tiny | default | full | paper)
#   dvc exp run -S evaluate.trials=5       # or change one value; DVC reruns what depends on it
# tests/test_pipeline.py checks that params.yaml equals the default composition.
defaults:
  - profile: default
  - _self_

seed: 0
