# Held-out comparison of grasp evaluators (pipelines/gpn_eval.py, more/evaluation/gpn_eval.py): on
# scenes the grasp data never saw, each evaluator's top grasp is executed from the same snapshot.
# Scenes and post-check modes are the profile's (conf/profile/default.yaml, gpn_eval.*), as dvc.yaml's
# gpn_eval stage passes them; a hand run writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_)
  - sim: default
  - grasp@analytic: analytic
  - grasp@gpn: gpn              # the trained network, once per post_checks mode below
  - _self_

gpn:
  model_dir: runs/train_gpn     # a train_gpn output folder; without its model.pt only the analytic evaluator runs
post_checks: ${oc.decode:${gpn_eval.post_checks}}   # the GPN's modes (default profile: [stable]; every mode:
                                                   # post_checks=[none,reference,stable])
scenes: ${gpn_eval.scenes}
seed: 1000                      # scene seed (the grasp data uses 0)
targets: 3                      # objects per scene made the target in turn
out: runs/manual/gpn_eval   # hand runs; the stage: runs/gpn_eval
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
