# The pipeline: collect_grasp -> train_gpn -> gpn_eval; collect_push -> train_ppn_stage1 -> stage2
# -> evaluate_{mcts,more,ppn} (planner x budget x suite) -> ablate_* -> ablate; train_ppn_stage2 -> lifelong@1
# -> lifelong@2 ... -> lifelong_rounds; real_eval; all of them -> report; demo.
# Parameters: params.yaml, which is conf/pipeline.yaml composed by Hydra (profile included):
# `dvc exp run -S profile=tiny` recomposes it, `python -m pipelines.params profile=tiny` too.
# Each stage is a thin Hydra entry point in pipelines/ and gets its values as overrides. The entry points'
# own configs include the same profile (conf/profile/default.yaml) and default to its values, so a hand
# run without those overrides plays what its stage plays (tests/test_pipeline.py checks every stage), but
# writes under runs/manual/: every stage passes its out= (its DVC outputs) explicitly.
# Analytics are off (.dvc/config, DVC_NO_ANALYTICS). Evaluations run one trial at a time and record
# nothing (evaluate.record: none), so their times are not shared with another process or a recorder.
stages:
  collect_grasp:
    cmd: python -m pipelines.collect_grasp out=runs/grasp_data scenes=${collect_grasp.scenes} seed=${seed}
    params:
      - collect_grasp
      - seed
    deps:
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/datasets.py
      - more/learning/gpn
      - pipelines/collect_grasp.py
      - conf/collect_grasp.yaml
      - conf/sim
    outs:
      - runs/grasp_data
  train_gpn:
    cmd: python -m pipelines.train_gpn data=runs/grasp_data out=runs/train_gpn train.epochs=${train_gpn.epochs} device=${device}
    params:
      - device
      - train_gpn
    deps:
      - runs/grasp_data
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/datasets.py
      - more/learning/gpn
      - pipelines/train_gpn.py
      - pipelines/compose.py
      - conf/train_gpn.yaml
      - conf/model/gpn_fast.yaml
      - conf/train/gpn.yaml
    outs:
      - runs/train_gpn/model.pt
      - runs/train_gpn/model.json:
          cache: false
      - runs/train_gpn/checkpoint.pt
    metrics:
      - runs/train_gpn/metrics.json:
          cache: false
    plots:
      - runs/train_gpn/metrics.csv:
          cache: false
  gpn_eval:
    cmd: python -m pipelines.gpn_eval gpn.model_dir=runs/train_gpn out=runs/gpn_eval scenes=${gpn_eval.scenes} 'post_checks=${gpn_eval.post_checks}' device=${device}
    params:
      - device
      - gpn_eval
    deps:
      - runs/train_gpn/model.pt
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/datasets.py
      - more/learning/gpn
      - more/evaluation/__init__.py
      - more/evaluation/gpn_eval.py
      - pipelines/gpn_eval.py
      - conf/gpn_eval.yaml
      - conf/sim
      - conf/grasp
    metrics:
      - runs/gpn_eval/metrics.json:
          cache: false
    outs:
      - runs/gpn_eval/grasps.csv:
          cache: false
      - runs/gpn_eval/summary.csv:
          cache: false

  collect_push:
    cmd: >-
      python -m pipelines.collect_push out=runs/push_data cases.n_cases=${collect_push.arrangements}
      'switches=${collect_push.switches}' trials=${collect_push.trials} planner.budget=${collect_push.budget}
      workers=${collect_push.workers} seed=${seed} episode.max_actions=${episode.max_actions}
      device=${device} executor=${executor} ray.address=${ray_address}
    params:
      - ray_address
      - executor
      - device
      - collect_push
      - episode.max_actions
      - seed
    deps:
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/viz
      - more/planning
      - more/evaluation/__init__.py
      - more/evaluation/episode.py
      - more/evaluation/metrics.py
      - more/evaluation/trials.py
      - pipelines/compose.py
      - pipelines/play.py
      - conf/sim
      - conf/episode
      - conf/grasp
      - more/learning/__init__.py
      - more/learning/datasets.py
      - more/learning/ppn/__init__.py
      - more/learning/ppn/labels.py
      - more/learning/ppn/store.py
      - more/evaluation/collect.py
      - pipelines/collect_push.py
      - conf/collect_push.yaml
      - conf/planner/mcts.yaml
      - conf/cases/train_generated.yaml
      - conf/ray
    outs:
      - runs/push_data
    metrics:
      - runs/push_data.stats.json:
          cache: false
  train_ppn_stage1:
    cmd: >-
      python -m pipelines.train_ppn data=runs/push_data out=runs/train_ppn/stage1 model=${train_ppn.model}
      train.epochs=${train_ppn.stage1_epochs} train.validate_epochs=${train_ppn.stage1_validate_epochs}
      device=${device}
    params:
      - device
      - train_ppn
    deps: &train_ppn_deps
      - runs/push_data
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/datasets.py
      - more/learning/ppn
      - pipelines/train_ppn.py
      - pipelines/compose.py
      - conf/train_ppn.yaml
      - conf/ppn_stage
      - conf/model
      - conf/train/ppn_stage1.yaml
      - conf/train/ppn_stage2.yaml
    outs:
      - runs/train_ppn/stage1/model.pt
      - runs/train_ppn/stage1/model.json:
          cache: false
      - runs/train_ppn/stage1/checkpoint.pt
    metrics:
      - runs/train_ppn/stage1/metrics.json:
          cache: false
    plots:
      - runs/train_ppn/stage1/metrics.csv:
          cache: false
  train_ppn_stage2:
    cmd: >-
      python -m pipelines.train_ppn train=ppn_stage2 data=runs/push_data out=runs/train_ppn/stage2
      model=${train_ppn.model} train.epochs=${train_ppn.stage2_epochs} train.init=runs/train_ppn/stage1/model.pt device=${device}
    params:
      - device
      - train_ppn
    deps:
      - runs/train_ppn/stage1/model.pt
      - runs/push_data
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/datasets.py
      - more/learning/ppn
      - pipelines/train_ppn.py
      - pipelines/compose.py
      - conf/train_ppn.yaml
      - conf/ppn_stage
      - conf/model
      - conf/train/ppn_stage1.yaml
      - conf/train/ppn_stage2.yaml
    outs:
      - runs/train_ppn/stage2/model.pt
      - runs/train_ppn/stage2/model.json:
          cache: false
      - runs/train_ppn/stage2/checkpoint.pt
    metrics:
      - runs/train_ppn/stage2/metrics.json:
          cache: false
    plots:
      - runs/train_ppn/stage2/metrics.csv:
          cache: false

  evaluate_mcts:
    matrix:
      suite: ${evaluate.suites}
      budget: ${evaluate.budgets}
    cmd: >-
      python -m pipelines.evaluate planner=mcts planner.budget=${item.budget} cases=${item.suite}
      grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
      trials=${evaluate.trials} limit=${evaluate.limit} seed=${seed} record=${evaluate.record}
      episode.max_actions=${episode.max_actions} out=runs/evaluate/${item.suite}/mcts-${item.budget}
      device=${device} workers=${evaluate.workers} executor=${executor} ray.address=${ray_address}
    params:
      - evaluate.workers
      - ray_address
      - executor
      - device
      - grasp
      - episode.max_actions
      - evaluate.trials
      - evaluate.limit
      - evaluate.record
      - seed
    deps:
      - runs/train_gpn/model.pt
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/gpn
      - conf/planner/mcts.yaml
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/viz
      - more/planning
      - more/evaluation/__init__.py
      - more/evaluation/episode.py
      - pipelines/compose.py
      - pipelines/play.py
      - conf/sim
      - conf/episode
      - conf/grasp
      - more/evaluation/trials.py
      - more/evaluation/metrics.py
      - pipelines/evaluate.py
      - conf/evaluate.yaml
      - conf/cases
      - conf/ray
    outs:
      - runs/evaluate/${item.suite}/mcts-${item.budget}/episodes.csv:
          cache: false
      - runs/evaluate/${item.suite}/mcts-${item.budget}/episodes.jsonl:   # the resume log: removed by DVC before a rerun
          cache: false
      - runs/evaluate/${item.suite}/mcts-${item.budget}/summary.csv:
          cache: false
    metrics:
      - runs/evaluate/${item.suite}/mcts-${item.budget}/summary.json:
          cache: false
  evaluate_more:
    matrix:
      suite: ${evaluate.suites}
      budget: ${evaluate.budgets}
    cmd: >-
      python -m pipelines.evaluate planner=more planner.budget=${item.budget} cases=${item.suite}
      grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
      trials=${evaluate.trials} limit=${evaluate.limit} seed=${seed} record=${evaluate.record}
      episode.max_actions=${episode.max_actions} out=runs/evaluate/${item.suite}/more-${item.budget}
      device=${device} workers=${evaluate.workers} executor=${executor} ray.address=${ray_address}
    params:
      - evaluate.workers
      - ray_address
      - executor
      - device
      - grasp
      - episode.max_actions
      - evaluate.trials
      - evaluate.limit
      - evaluate.record
      - seed
    deps: &guided_deps
      - runs/train_gpn/model.pt
      - more/learning/gpn
      - runs/train_ppn/stage2/model.pt
      - conf/planner/more.yaml
      - conf/planner/ppn.yaml
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/ppn
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/viz
      - more/planning
      - more/evaluation/__init__.py
      - more/evaluation/episode.py
      - pipelines/compose.py
      - pipelines/play.py
      - conf/sim
      - conf/episode
      - conf/grasp
      - more/evaluation/trials.py
      - more/evaluation/metrics.py
      - pipelines/evaluate.py
      - conf/evaluate.yaml
      - conf/cases
      - conf/ray
    outs:
      - runs/evaluate/${item.suite}/more-${item.budget}/episodes.csv:
          cache: false
      - runs/evaluate/${item.suite}/more-${item.budget}/episodes.jsonl:   # the resume log: removed by DVC before a rerun
          cache: false
      - runs/evaluate/${item.suite}/more-${item.budget}/summary.csv:
          cache: false
    metrics:
      - runs/evaluate/${item.suite}/more-${item.budget}/summary.json:
          cache: false
  evaluate_ppn:
    foreach: ${evaluate.suites}
    do:
      cmd: >-
        python -m pipelines.evaluate planner=ppn cases=${item} trials=${evaluate.trials}
        grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
        limit=${evaluate.limit} seed=${seed} record=${evaluate.record} episode.max_actions=${episode.max_actions}
        out=runs/evaluate/${item}/ppn-0
        device=${device} workers=${evaluate.workers} executor=${executor} ray.address=${ray_address}
      params:
        - evaluate.workers
        - ray_address
        - executor
        - device
        - grasp
        - episode.max_actions
        - evaluate.trials
        - evaluate.limit
        - evaluate.record
        - seed
      deps: *guided_deps
      outs:
        - runs/evaluate/${item}/ppn-0/episodes.csv:
            cache: false
        - runs/evaluate/${item}/ppn-0/episodes.jsonl:   # the resume log: removed by DVC before a rerun
            cache: false
        - runs/evaluate/${item}/ppn-0/summary.csv:
            cache: false
      metrics:
        - runs/evaluate/${item}/ppn-0/summary.json:
            cache: false

  ablate_train:
    foreach: ${ablate.fractions}
    do:
      cmd:
        - >-
          python -m pipelines.train_ppn data=runs/push_data out=runs/ablate/data-${item}/stage1
          model=${train_ppn.model} train.epochs=${train_ppn.stage1_epochs} train.data_ratio=${item} device=${device}
          train.validate_epochs=0
        - >-
          python -m pipelines.train_ppn train=ppn_stage2 data=runs/push_data out=runs/ablate/data-${item}/stage2
          model=${train_ppn.model} train.epochs=${train_ppn.stage2_epochs} train.data_ratio=${item}
          train.init=runs/ablate/data-${item}/stage1/model.pt device=${device}
      params:
        - device
        - train_ppn
      deps: *train_ppn_deps
      outs:
        - runs/ablate/data-${item}/stage1
        - runs/ablate/data-${item}/stage2
  ablate_more:
    matrix:
      fraction: ${ablate.fractions}
      budget: ${ablate.budgets}
    cmd: >-
      python -m pipelines.evaluate planner=more planner.budget=${item.budget} cases=${ablate.suite}
      grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
      planner.prior.model_dir=runs/ablate/data-${item.fraction}/stage2 trials=${ablate.trials}
      limit=${evaluate.limit} seed=${seed} record=${evaluate.record} episode.max_actions=${episode.max_actions}
      out=runs/ablate/data-${item.fraction}/more-${item.budget} device=${device}
    params:
      - device
      - grasp
      - episode.max_actions
      - ablate.suite
      - ablate.trials
      - evaluate.limit
      - evaluate.record
      - seed
    deps:
      - runs/train_gpn/model.pt
      - more/learning/gpn
      - runs/ablate/data-${item.fraction}/stage2
      - conf/planner/more.yaml
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/ppn
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/viz
      - more/planning
      - more/evaluation/__init__.py
      - more/evaluation/episode.py
      - pipelines/compose.py
      - pipelines/play.py
      - conf/sim
      - conf/episode
      - conf/grasp
      - more/evaluation/trials.py
      - more/evaluation/metrics.py
      - pipelines/evaluate.py
      - conf/evaluate.yaml
      - conf/cases
      - conf/ray
    outs:
      - runs/ablate/data-${item.fraction}/more-${item.budget}/episodes.csv:
          cache: false
      - runs/ablate/data-${item.fraction}/more-${item.budget}/episodes.jsonl:   # the resume log: removed by DVC before a rerun
          cache: false
      - runs/ablate/data-${item.fraction}/more-${item.budget}/summary.csv:
          cache: false
    metrics:
      - runs/ablate/data-${item.fraction}/more-${item.budget}/summary.json:
          cache: false
  ablate_depth:
    matrix:
      depth: ${ablate.depths}
      budget: ${ablate.depth_budgets}
    cmd: >-
      python -m pipelines.evaluate planner=more planner.budget=${item.budget} planner.search.max_depth=${item.depth}
      grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
      cases=${ablate.suite} trials=${ablate.trials} limit=${evaluate.limit} seed=${seed} record=${evaluate.record}
      episode.max_actions=${episode.max_actions} out=runs/ablate/depth-${item.depth}/more-${item.budget} device=${device}
    params:
      - device
      - grasp
      - episode.max_actions
      - ablate.suite
      - ablate.trials
      - evaluate.limit
      - evaluate.record
      - seed
    deps: *guided_deps
    outs:
      - runs/ablate/depth-${item.depth}/more-${item.budget}/episodes.csv:
          cache: false
      - runs/ablate/depth-${item.depth}/more-${item.budget}/episodes.jsonl:   # the resume log: removed by DVC before a rerun
          cache: false
      - runs/ablate/depth-${item.depth}/more-${item.budget}/summary.csv:
          cache: false
    metrics:
      - runs/ablate/depth-${item.depth}/more-${item.budget}/summary.json:
          cache: false
  ablate_grasp:
    # The grasp evaluators as a factor (issue 19): MCTS-N and MORE-N on both suites under other
    # (execution, planning) evaluators than the main evaluation's (params grasp).
    matrix:
      suite: ${evaluate.suites}
      planner: [mcts, more]
      grasp: ${ablate.grasps}
    cmd: >-
      python -m pipelines.evaluate planner=${item.planner} planner.budget=${ablate.grasp_budget} cases=${item.suite}
      grasp@grasp.execution=${item.grasp.execution} grasp@grasp.planning=${item.grasp.planning}
      trials=${ablate.trials} limit=${evaluate.limit} seed=${seed} record=${evaluate.record}
      episode.max_actions=${episode.max_actions}
      out=runs/ablate/grasp-${item.grasp.execution}-${item.grasp.planning}/${item.suite}/${item.planner}-${ablate.grasp_budget} device=${device}
    params:
      - device
      - ablate.grasps
      - ablate.grasp_budget
      - ablate.trials
      - episode.max_actions
      - evaluate.limit
      - evaluate.record
      - seed
    deps:
      - runs/train_gpn/model.pt
      - more/learning/gpn
      - runs/train_ppn/stage2/model.pt
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/ppn
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/viz
      - more/planning
      - more/evaluation/__init__.py
      - more/evaluation/episode.py
      - pipelines/compose.py
      - pipelines/play.py
      - conf/sim
      - conf/episode
      - conf/grasp
      - more/evaluation/trials.py
      - more/evaluation/metrics.py
      - pipelines/evaluate.py
      - conf/evaluate.yaml
      - conf/cases
      - conf/ray
      - conf/planner
    outs:
      - runs/ablate/grasp-${item.grasp.execution}-${item.grasp.planning}/${item.suite}/${item.planner}-${ablate.grasp_budget}/episodes.csv:
          cache: false
      - runs/ablate/grasp-${item.grasp.execution}-${item.grasp.planning}/${item.suite}/${item.planner}-${ablate.grasp_budget}/episodes.jsonl:
          cache: false
      - runs/ablate/grasp-${item.grasp.execution}-${item.grasp.planning}/${item.suite}/${item.planner}-${ablate.grasp_budget}/summary.csv:
          cache: false
    metrics:
      - runs/ablate/grasp-${item.grasp.execution}-${item.grasp.planning}/${item.suite}/${item.planner}-${ablate.grasp_budget}/summary.json:
          cache: false
  ablate:
    cmd: >-
      python -m pipelines.ablate main_runs=runs/evaluate/${ablate.suite} ablate_runs=runs/ablate
      ppn=runs/train_ppn/stage2 out=runs/ablation.csv grasp.execution=${grasp.execution}
      grasp.planning=${grasp.planning}
    params:
      - ablate.suite
      - grasp
    deps:
      - runs/evaluate
      - runs/ablate
      - runs/train_ppn/stage2/metrics.json
      - more/__init__.py
      - more/infra/__init__.py
      - more/infra/atomic.py
      - more/infra/resume.py
      - more/infra/stamp.py
      - more/evaluation/__init__.py
      - more/evaluation/metrics.py
      - more/evaluation/results.py
      - pipelines/__init__.py
      - pipelines/ablate.py
      - conf/ablate.yaml
    plots:
      - runs/ablation.csv:
          cache: false

  lifelong:
    # The interleaving loop (more/evaluation/lifelong.py), one stage per round after round 0 (collect_push +
    # train_ppn): MORE with the previous round's PPN collects trees on new training arrangements,
    # the previous PPN fine-tunes on every round's data, MORE-N with it is evaluated on the hard
    # suite. Each item names its previous PPN and the datasets so far (params lifelong.rounds);
    # the data dependency is the last of them (each earlier one is upstream of it).
    foreach: ${lifelong.rounds}
    do:
      cmd: >-
        python -m pipelines.lifelong round=${key} prev=${item.prev} 'data=${item.data}'
        grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
        root=runs/lifelong out=runs/lifelong/round-${key} collect.base=${collect_push.arrangements}
        collect.arrangements=${lifelong.arrangements} 'collect.switches=${lifelong.switches}'
        collect.trials=${lifelong.trials} collect.planner.budget=${lifelong.budget} collect.workers=${lifelong.workers}
        train.epochs=${lifelong.epochs} evaluate.planner.budget=${lifelong.eval_budget}
        evaluate.limit=${lifelong.limit} evaluate.trials=${lifelong.eval_trials} seed=${seed} device=${device}
        episode.max_actions=${episode.max_actions} collect.executor=${executor} ray.address=${ray_address}
      params:
        - device
        - executor
        - ray_address
        - grasp
        - episode.max_actions
        - lifelong.arrangements
        - lifelong.switches
        - lifelong.trials
        - lifelong.budget
        - lifelong.workers
        - lifelong.epochs
        - lifelong.eval_budget
        - lifelong.limit
        - lifelong.eval_trials
        - collect_push.arrangements
        - seed
      deps:
        - runs/train_gpn/model.pt
        - more/learning/gpn
        - ${item.prev}/model.pt
        - ${item.last_data}
        - more/__init__.py
        - more/infra
        - more/world
        - pipelines/__init__.py
        - more/search
        - more/viz
        - more/planning
        - more/evaluation/__init__.py
        - more/evaluation/episode.py
        - more/evaluation/metrics.py
        - more/evaluation/trials.py
        - pipelines/compose.py
        - pipelines/play.py
        - conf/sim
        - conf/episode
        - conf/grasp
        - more/learning/__init__.py
        - more/learning/backbone.py
        - more/learning/checkpoint.py
        - more/learning/datasets.py
        - more/learning/ppn
        - more/evaluation/collect.py
        - more/evaluation/trials.py
        - more/evaluation/metrics.py
        - more/evaluation/lifelong.py
        - pipelines/lifelong.py
        - conf/lifelong.yaml
        - conf/ray
        - conf/planner/more.yaml
        - conf/train/ppn_stage2.yaml
        - conf/cases
      outs:
        - runs/lifelong/round-${key}/data
        - runs/lifelong/round-${key}/ppn/model.pt
        - runs/lifelong/round-${key}/ppn/model.json:
            cache: false
        - runs/lifelong/round-${key}/ppn/checkpoint.pt
        - runs/lifelong/round-${key}/eval/episodes.csv:
            cache: false
        - runs/lifelong/round-${key}/eval/episodes.jsonl:   # the resume log: removed by DVC before a rerun
            cache: false
        - runs/lifelong/round-${key}/eval/summary.csv:
            cache: false
      metrics:
        - runs/lifelong/round-${key}/round.json:
            cache: false
        - runs/lifelong/round-${key}/ppn/metrics.json:
            cache: false
        - runs/lifelong/round-${key}/eval/summary.json:
            cache: false
      plots:
        - runs/lifelong/round-${key}/ppn/metrics.csv:
            cache: false
  lifelong_rounds:
    # runs/lifelong/rounds.csv: round 0 and every round's data, times and MORE-N figures. It depends
    # on the last round (lifelong.last), which depends on every earlier one.
    cmd: >-
      python -m pipelines.lifelong_rounds root=runs/lifelong table.last=${lifelong.last}
      evaluate.planner.budget=${lifelong.eval_budget} evaluate.trials=${lifelong.eval_trials}
    params:
      - lifelong.last
      - lifelong.eval_budget
      - lifelong.eval_trials
    deps:
      - runs/lifelong/round-${lifelong.last}/round.json
      - runs/lifelong/round-${lifelong.last}/eval/episodes.csv
      - runs/push_data
      - runs/push_data.stats.json
      - runs/train_ppn/stage1/metrics.csv
      - runs/train_ppn/stage2/metrics.csv
      - runs/evaluate/hard/more-${lifelong.eval_budget}/episodes.csv
      - more/learning/gpn   # the round's grasp evaluators (conf/lifelong.yaml), never queried here
      - more/__init__.py
      - more/infra
      - more/world
      - pipelines/__init__.py
      - more/search
      - more/viz
      - more/planning
      - more/evaluation/__init__.py
      - more/evaluation/episode.py
      - pipelines/compose.py
      - pipelines/play.py
      - conf/sim
      - conf/episode
      - conf/grasp
      - more/learning/__init__.py
      - more/learning/backbone.py
      - more/learning/checkpoint.py
      - more/learning/datasets.py
      - more/learning/ppn
      - more/evaluation/collect.py
      - more/evaluation/trials.py
      - more/evaluation/metrics.py
      - more/evaluation/lifelong.py
      - pipelines/lifelong.py
      - pipelines/lifelong_rounds.py
      - conf/lifelong.yaml
      - conf/ray
      - conf/planner/more.yaml
      - conf/train/ppn_stage2.yaml
      - conf/cases
    outs:
      - runs/lifelong/rounds.csv:
          cache: false

  real_eval:
    # The robot stage on the simulated reality: MORE-10, MCTS-10 and the PPN through the robot
    # interface, planning on perceived poses (Table III).
    foreach:
      more-10: {planner: more, budget: 10}
      mcts-10: {planner: mcts, budget: 10}
      ppn-0: {planner: ppn, budget: 0}
    do:
      cmd: >-
        python -m pipelines.real_eval planner=${item.planner} planner.budget=${item.budget} robot=sim_real
        grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
        cases=${real_eval.suite} limit=${real_eval.cases} trials=${real_eval.trials} seed=${seed}
        record=${real_eval.record} episode.max_actions=${episode.max_actions} out=runs/real_eval/${key} device=${device}
      params:
        - device
        - grasp
        - episode.max_actions
        - real_eval
        - seed
      deps:
        - runs/train_gpn/model.pt
        - more/learning/gpn
        - runs/train_ppn/stage2/model.pt
        - more/__init__.py
        - more/infra
        - more/world
        - pipelines/__init__.py
        - more/search
        - more/viz
        - more/planning
        - more/evaluation/__init__.py
        - more/evaluation/episode.py
        - more/evaluation/metrics.py
        - more/evaluation/trials.py
        - pipelines/compose.py
        - pipelines/play.py
        - conf/sim
        - conf/episode
        - conf/grasp
        - more/learning/__init__.py
        - more/learning/backbone.py
        - more/learning/checkpoint.py
        - more/learning/ppn
        - more/evaluation/trials.py
        - more/evaluation/metrics.py
        - more/robot
        - pipelines/real_eval.py
        - conf/real_eval.yaml
        - conf/perception
        - conf/robot
        - conf/planner
        - conf/cases
      outs:
        - runs/real_eval/${key}/episodes.csv:
            cache: false
        - runs/real_eval/${key}/episodes.jsonl:   # the resume log: removed by DVC before a rerun
            cache: false
        - runs/real_eval/${key}/summary.csv:
            cache: false
        - runs/real_eval/${key}/perception.csv:
            cache: false
        - runs/real_eval/${key}/perception.jsonl:
            cache: false
      metrics:
        - runs/real_eval/${key}/summary.json:
            cache: false
        - runs/real_eval/${key}/perception.json:
            cache: false

  novel_eval:
    # The robot stage among objects the planner has never seen (Table IV): the novel suite through
    # robot=sim_real, planning on the true shapes, on prisms reconstructed from the frame, or on the
    # six-shape perception (profile novel.runs).
    foreach: ${novel.runs}
    do:
      cmd: >-
        python -m pipelines.real_eval planner=${item.planner} planner.budget=${item.budget} robot=sim_real
        perception=${item.perception} grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
        cases=${novel.suite} limit=${novel.cases} trials=${novel.trials} seed=${seed}
        record=${item.record} episode.max_actions=${episode.max_actions}
        out=runs/novel/${item.perception}/${item.planner}-${item.budget} device=${device}
      params:
        - device
        - grasp
        - episode.max_actions
        - novel.suite
        - novel.cases
        - novel.trials
        - seed
      deps:
        - runs/train_gpn/model.pt
        - more/learning/gpn
        - runs/train_ppn/stage2/model.pt
        - more/__init__.py
        - more/infra
        - more/world
        - pipelines/__init__.py
        - more/search
        - more/viz
        - more/planning
        - more/evaluation/__init__.py
        - more/evaluation/episode.py
        - more/evaluation/metrics.py
        - more/evaluation/trials.py
        - pipelines/compose.py
        - pipelines/play.py
        - conf/sim
        - conf/episode
        - conf/grasp
        - more/learning/__init__.py
        - more/learning/backbone.py
        - more/learning/checkpoint.py
        - more/learning/ppn
        - more/evaluation/trials.py
        - more/evaluation/metrics.py
        - more/robot
        - pipelines/real_eval.py
        - conf/real_eval.yaml
        - conf/perception
        - conf/robot
        - conf/planner
        - conf/cases
      outs:   # the whole folder: its recordings (record=first) are named by case
        - runs/novel/${item.perception}/${item.planner}-${item.budget}:
            cache: false

  report:
    cmd: python -m reports.build out=reports/out
    params:
      - profile_name
      - evaluate
      - ablate
      - grasp
    deps:
      - runs/evaluate
      - runs/ablate
      - runs/ablation.csv
      - runs/real_eval
      - runs/novel
      - runs/lifelong/rounds.csv
      - runs/train_ppn/stage2/model.pt
      - runs/demo
      - runs/push_data
      - more
      - pipelines/__init__.py
      - pipelines/compose.py
      - reports/__init__.py
      - reports/build.py
      - reports/fig_ablation.py
      - reports/fig_per_case.py
      - reports/fig_ppn_io.py
      - reports/fig_ppn_labels.py
      - reports/fig_tree.py
      - reports/novel.py
      - reports/paper.py
      - reports/plotting.py
      - reports/tables.py
      - conf/report.yaml
      - conf/planner/more.yaml
      - conf/cases
      - conf/grasp
    outs:
      - reports/out:
          cache: false

  demo:
    foreach: [mcts, more]
    do:
      cmd: >-
        python -m pipelines.demo planner=${item} planner.budget=${demo.budget} seed=${seed} out=runs/demo/${item}
        grasp@grasp.execution=${grasp.execution} grasp@grasp.planning=${grasp.planning}
        episode.max_actions=${episode.max_actions} device=${device}
      params:
        - device
        - grasp
        - episode.max_actions
        - demo
        - seed
      deps:
        - runs/train_gpn/model.pt
        - more/learning/gpn
        - runs/train_ppn/stage2/model.pt
        - more/__init__.py
        - more/infra
        - more/world
        - pipelines/__init__.py
        - more/search
        - more/viz
        - more/planning
        - more/evaluation/__init__.py
        - more/evaluation/episode.py
        - more/evaluation/metrics.py
        - more/evaluation/trials.py
        - pipelines/compose.py
        - pipelines/play.py
        - conf/sim
        - conf/episode
        - conf/grasp
        - more/learning/__init__.py
        - more/learning/backbone.py
        - more/learning/checkpoint.py
        - more/learning/ppn
        - pipelines/demo.py
        - conf/demo.yaml
        - conf/planner
      outs:
        - runs/demo/${item}    # episode-000.rrd, result.json and the case file played

plots:
  - runs/train_gpn/metrics.csv:
      x: epoch
      y: [train_loss, val_loss, val_auc, val_precision_08]
  - runs/train_ppn/stage1/metrics.csv:
      x: epoch
      y: [train_loss, val_loss, val_top1, val_top3, random_top3]
  - runs/train_ppn/stage2/metrics.csv:
      x: epoch
      y: [train_loss, val_loss, val_top1, val_top3, random_top3]
  - runs/ablation.csv:
      x: budget
      y: [actions_per_case, time_s]
