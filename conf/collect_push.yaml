# PPN data collection (pipelines/collect_push.py): MCTS plays every (arrangement, switch, trial)
# with the paper's collection settings and every search tree is stored (more/learning/ppn/store.py).
# The defaults are the profile's (conf/profile/default.yaml): its collect_push section and episode
# rules, as dvc.yaml's collect_push stage passes them; a hand run writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_: collect_push.*, episode)
  - sim: default
  - grasp@grasp.execution: analytic   # the trees' labels: analytic whatever the profile evaluates with (the
  - grasp@grasp.planning: analytic    # lifelong rounds collect under the same: conf/lifelong.yaml)
  - planner: mcts
  - cases: train_generated
  - ray: local          # used with executor=ray: ray=cluster (address auto) or ray.address=ray://<head>:10001
  - _self_

cases:
  n_cases: ${collect_push.arrangements}   # seeded training arrangements
planner:
  budget: ${collect_push.budget}   # N_max for collection (docs/REFERENCE.md §8)
  search:
    max_depth: 4
    early_stop: true    # trees are saved with early stop on (unlike the reference as shipped, §13.4)
    early_after: 50     # ... but only after 50 iterations
switches: ${oc.decode:${collect_push.switches}}   # object k becomes the target (k beyond an arrangement's objects: skipped)
trials: ${collect_push.trials}   # episodes per (arrangement, switch); the paper ran 5
seed: 0
workers: ${collect_push.workers}   # workers, one execution + one planning PyBullet client each
executor: local       # local (spawned processes; workers=1: this process) | ray (one Ray actor per worker)
# executor, workers and ray say where shards run, not how: they stay out of the dataset's settings,
# so a folder collected locally can be extended on Ray (and the other way round).
out: runs/manual/push_data   # hand runs; the stage: runs/push_data
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries
stats: ${out}.stats.json   # this run's shards, transitions, seconds and transitions/min (DVC metrics)

hydra:
  run:
    dir: ${out}/.hydra-run
  job:
    chdir: false
