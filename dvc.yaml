# The pipeline. Parameters are composed by Hydra from conf/; each stage is a thin entry point in
# pipelines/. For now one stage: a recorded MCTS-10 episode (the other stages come with the networks).
stages:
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
