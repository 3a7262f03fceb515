# Evaluation (pipelines/evaluate.py): planner x case suite x trials -> episodes.csv, summary.csv, .rrd
# The defaults are the profile's (conf/profile/default.yaml; `profile=tiny` for another): its grasp
# evaluators, episode rules, trials, limit, workers and recording, as dvc.yaml's evaluate_* stages pass
# them, so a hand run plays the report's row of its planner, budget and suite; it writes under runs/manual/.
defaults:
  - profile: default    # the pipeline's settings (package _global_: evaluate.trials, grasp.execution, episode ...)
  - sim: default
  - grasp@grasp.execution: ${evaluators/execution}   # the profile's (grasp.execution): executes a grasp when its
                                                     # score > episode.grasp_threshold
  - grasp@grasp.planning: ${evaluators/planning}     # the profile's (grasp.planning): terminal (graspable)
                                                     # states in planning, score > 1.0
  - planner: mcts
  - cases: hard
  - ray: local          # used with executor=ray: ray=cluster (address auto) or ray.address=ray://<head>:10001
  - _self_

trials: ${evaluate.trials}
limit: ${evaluate.limit}   # evaluate only the suite's first N cases (0: all)
seed: 0
record: ${evaluate.record}   # rerun recordings: first (trial of each case) | all | none (false = none) | live
viewer: null          # record=live streams to this viewer (null: rerun+http://127.0.0.1:9876/proxy, `make view`)
out: runs/manual/evaluate/${cases.suite}/${planner.name}-${planner.budget}   # hand runs; the stages: runs/evaluate/
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries
resume: true          # false: start afresh (an old resume log of other settings is moved aside, never mixed)
# Fan-out of the (case, trial) items (more.infra.fanout). Keep workers: 1 for every reported figure: time
# per case is only measured right one trial at a time with nothing else on the machine. More workers
# (each with its own worlds and planner copy) give the same rows but the time columns, faster.
workers: ${evaluate.workers}
executor: local       # local (spawned processes) | ray (one Ray actor per worker)

hydra:
  run:
    dir: ${out}/.hydra-run
  sweep:
    dir: runs/manual/evaluate/.multirun
    subdir: ${hydra.job.num}
  job:
    chdir: false
