# The DVC pipeline's parameters: params.yaml is this config composed by Hydra (DVC's Hydra
# composition, .dvc/config `hydra`), and dvc.yaml's stage commands pass its values to the stages'
# own Hydra entry points as overrides. So
#   dvc repro                              # the committed params.yaml: the default profile
#   dvc exp run -S profile=tiny            # recompose with another profile (tiny | default | full | paper)
#   dvc exp run -S evaluate.trials=5       # or change one value; DVC reruns what depends on it
# tests/test_pipeline.py checks that params.yaml equals the default composition. Every entry point's
# config includes the same profile (`- profile: default`) for its defaults, so a stage's command without
# the profile's values plays the same (checked there too), into runs/manual/ instead of the stage's outs.
defaults:
  - profile: default
  - _self_

seed: 0
# Where the work runs; none of these changes what is computed (up to the GPU's float rounding):
device: auto          # auto (CUDA when present) | cpu | cuda: both trainings and every network query
executor: local       # collect_push and evaluate fan-out: local (processes) | ray (one Ray actor per worker)
ray_address: local    # with executor=ray: local (an instance for the run) | auto (this node's cluster) | ray://<head>:10001
