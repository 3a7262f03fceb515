# The interleaving (lifelong) loop, one round per run (pipelines/lifelong.py, more/evaluation/lifelong.py):
#   python -m pipelines.lifelong                   # round 1 from the pipeline's PPN -> runs/manual/lifelong/round-1
#   python -m pipelines.lifelong rounds=3          # rounds 1..3 in sequence under ${root}, each from the last
# A round: (a) MORE with the previous round's PPN as prior solves new training arrangements and its
# trees become the round's dataset (${out}/data); (b) the previous PPN is fine-tuned on the union of
# every round's data (${out}/ppn); (c) MORE-N with the new PPN is evaluated (${out}/eval).
# The defaults are the profile's (conf/profile/default.yaml): its lifelong section, grasp evaluators
# and episode rules, as dvc.yaml's lifelong@<round> stages pass them; a hand run writes under runs/manual/.
# (The profile's `evaluate` section, the main evaluation's, shares the key: `evaluate.*` below are the
# round's evaluation.)
defaults:
  - profile: default    # the pipeline's settings (package _global_: lifelong.*, grasp, episode ...)
  - sim: default
  - grasp@grasp.execution: ${evaluators/execution}   # the round's evaluation: the profile's (grasp.execution)
  - grasp@grasp.planning: ${evaluators/planning}
  - planner@collect.planner: more
  - grasp@collect.grasp.execution: analytic   # the rounds' trees under round 0's evaluators (collect_push)
  - grasp@collect.grasp.planning: analytic
  - cases@collect.cases: train_generated
  - train@train: ppn_stage2
  - planner@evaluate.planner: more
  - cases@evaluate.cases: hard
  - ray: local          # used with collect.executor=ray: ray=cluster (address auto) or ray.address=ray://<head>:10001
  - _self_

round: 1                      # this round's index (>= 1; round 0 is collect_push + train_ppn)
prev: runs/train_ppn/stage2   # the previous round's PPN: a train_ppn output folder (model.json + model.pt)
data: [runs/push_data]        # the datasets of every earlier round (round 0: runs/push_data)
out: ${root}/round-${round}
device: auto          # auto (CUDA when present) | cpu | cuda: every network this run trains or queries
root: runs/manual/lifelong    # hand runs; the stages: runs/lifelong
rounds: 0                     # > 0: run rounds 1..rounds in sequence under ${root} from prev and data (round 0's)
seed: 0

collect:
  base: ${collect_push.arrangements}     # round 0's arrangement count: round k plays arrangements
  arrangements: ${lifelong.arrangements} #   base + (k-1) * arrangements ... base + k * arrangements - 1 (new ones)
  switches: ${oc.decode:${lifelong.switches}}   # object k made the target, as collect_push (which uses 0..4)
  trials: ${lifelong.trials}
  workers: ${lifelong.workers}
  executor: local             # local (spawned processes) | ray (one Ray actor per worker)
  planner:                    # MORE (conf/planner/more.yaml) with the previous PPN as prior
    budget: ${lifelong.budget}   # N_max per decision while collecting
    search:
      early_after: 50         # early stop only after 50 iterations, as collect_push (MORE's own -1 stops at the
                              # first graspable child: ~2 transitions per shard instead of ~9 here)
    prior:
      model_dir: ${prev}
train:                        # ppn_stage2 (batch 28, lr 1e-5, cosine to 1e-8) from the previous PPN
  epochs: ${lifelong.epochs}
  init: null                  # always ${prev}/model.pt (set by the loop; model.json gives the architecture)
evaluate:
  planner:
    budget: ${lifelong.eval_budget}   # MORE-N with the round's PPN
    prior:
      model_dir: ${out}/ppn
  limit: ${lifelong.limit}    # first N cases of the suite (0: all)
  trials: ${lifelong.eval_trials}

round0:                       # round 0's outputs, for the rounds table (pipelines.lifelong_rounds)
  data: runs/push_data
  stats: ${.data}.stats.json  # collect_push's timing
  train: [runs/train_ppn/stage1, runs/train_ppn/stage2]
  eval: runs/evaluate/hard/more-${evaluate.planner.budget}   # the main evaluation of MORE-N (same suite)
table:
  last: ${round}              # rounds 1..last (folders ${root}/round-<k>) after round 0 (the lifelong_rounds
                              # stage: table.last=${lifelong.last}, the chain's last)
  out: ${root}/rounds.csv

hydra:
  run:
    dir: ${root}/.hydra-run/round-${round}
  job:
    chdir: false
