# Grasp data collection (pipelines/collect_grasp.py): random dropped scenes, many grasps each.
# The scene count is the profile's (conf/profile/default.yaml, collect_grasp.scenes), as dvc.yaml's
# collect_grasp stage passes it; a hand run writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_)
  - sim: default
  - _self_

scenes: ${collect_grasp.scenes}   # default profile: 120, ~4 min here (80 gave 94.7 % held-out precision, 120 gave 99 %)
seed: 0
workers: 2            # processes playing the scenes (a scene depends on its index and the seed only)
collect:
  _target_: more.learning.gpn.data.CollectConfig
  objects: 10
  trials: 40
  analytic: 0.4       # share of analytic proposals (mostly successes); the rest random pixels
  model: 0.0          # share proposed by the current network (needs model_dir)
model_dir: null       # a train_gpn output folder, for collection rounds after the first
out: runs/manual/grasp_data   # hand runs; the stage: runs/grasp_data

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
