# The pipeline. Each stage is a thin Hydra entry point in pipelines/; parameters come from conf/
# (overrides on the stage command line). Analytics are off (.dvc/config, DVC_NO_ANALYTICS).
stages:
  collect_grasp:
    cmd: python -m pipelines.collect_grasp out=runs/grasp_data
    deps:
      - more/sim
      - more/grasp/data.py
      - more/grasp/analytic.py
      - pipelines/collect_grasp.py
      - conf/collect_grasp.yaml
      - conf/sim
    outs:
      - runs/grasp_data
  train_gpn:
    cmd: python -m pipelines.train_gpn data=runs/grasp_data out=runs/train_gpn
    deps:
      - runs/grasp_data
      - more/nets/backbone.py
      - more/nets/gpn.py
      - more/grasp/train.py
      - pipelines/train_gpn.py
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
    cmd: python -m more.grasp.evaluate --model-dir runs/train_gpn --out runs/gpn_eval
    deps:
      - runs/train_gpn/model.pt
      - more/grasp
    metrics:
      - runs/gpn_eval/metrics.json:
          cache: false
    outs:
      - runs/gpn_eval/grasps.csv:
          cache: false
      - runs/gpn_eval/summary.csv:
          cache: false
  collect_push:
    cmd: python -m pipelines.collect_push out=runs/push_data
    deps:
      - more/sim
      - more/search
      - more/actions.py
      - more/cases.py
      - more/scenes.py
      - more/planning.py
      - more/planner.py
      - more/episode.py
      - more/evaluation.py
      - more/grasp/analytic.py
      - more/push/collect.py
      - more/push/store.py
      - pipelines/collect_push.py
      - conf/collect_push.yaml
      - conf/sim
      - conf/grasp
      - conf/planner/mcts.yaml
      - conf/cases/train_generated.yaml
    outs:
      - runs/push_data
    metrics:
      - runs/push_data.stats.json:
          cache: false
  train_ppn_stage1:
    cmd: python -m pipelines.train_ppn data=runs/push_data out=runs/train_ppn/stage1
    deps:
      - runs/push_data
      - more/nets
      - more/push/labels.py
      - more/push/prior.py
      - more/push/train.py
      - pipelines/train_ppn.py
      - conf/train_ppn.yaml
      - conf/model/ppn_fast.yaml
      - conf/train/ppn_stage1.yaml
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
    cmd: python -m pipelines.train_ppn train=ppn_stage2 data=runs/push_data out=runs/train_ppn/stage2
      train.init=runs/train_ppn/stage1/model.pt
    deps:
      - runs/push_data
      - runs/train_ppn/stage1/model.pt
      - more/nets
      - more/push/labels.py
      - more/push/prior.py
      - more/push/train.py
      - pipelines/train_ppn.py
      - conf/train_ppn.yaml
      - conf/model/ppn_fast.yaml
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
  demo:
    cmd: python -m pipelines.demo out=runs/demo
    deps:
      - more
      - pipelines/demo.py
      - conf/demo.yaml
      - conf/sim
      - conf/grasp
      - conf/planner
    outs:
      - runs/demo/episode-000.rrd
      - runs/demo/result.json:
          cache: false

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
