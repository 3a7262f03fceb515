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
      - more/nets
      - more/grasp/train.py
      - pipelines/train_gpn.py
      - conf/train_gpn.yaml
      - conf/model
      - conf/train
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
