# Evaluation (pipelines/evaluate.py): planner x case suite x trials -> episodes.csv, summary.csv, .rrd
defaults:
  - sim: default
  - episode: default    # action cap, grasp threshold
  - grasp@grasp.execution: analytic   # execute a grasp when its score > episode.grasp_threshold
  - grasp@grasp.planning: analytic    # terminal (graspable) states in planning: score > 1.0
  - planner: mcts
  - cases: hard
  - ray: local          # used with executor=ray: ray=cluster (address auto) or ray.address=ray://<head>:10001
  - _self_

trials: 5
limit: 0              # evaluate only the suite's first N cases (0: all)
seed: 0
record: first         # rerun recordings: first (trial of each case) | all | none (false = none) | live
viewer: null          # record=live streams to this viewer (null: rerun+http://127.0.0.1:9876/proxy, `make view`)
out: runs/evaluate/${cases.suite}/${planner.name}-${planner.budget}   # one folder per suite, planner and budget
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries
resume: true          # false: start afresh (an old resume log of other settings is moved aside, never mixed)
# Fan-out of the (case, trial) items (more.infra.fanout). Keep workers: 1 for every reported figure: time
# per case is only measured right one trial at a time with nothing else on the machine. More workers
# (each with its own worlds and planner copy) give the same rows but the time columns, faster.
workers: 1
executor: local       # local (spawned processes) | ray (one Ray actor per worker)

hydra:
  run:
    dir: ${out}/.hydra-run
  sweep:
    dir: runs/evaluate/.multirun
    subdir: ${hydra.job.num}
  job:
    chdir: false
