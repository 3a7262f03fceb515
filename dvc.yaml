# The pipeline. Parameters are composed by Hydra from conf/; each stage is a thin entry point in
# pipelines/. For now one stage: the scripted demo episode (the planners' stages come with them).
stages:
  demo:
    cmd: python -m pipelines.demo out=runs/demo
    deps:
      - more
      - pipelines/demo.py
      - conf/demo.yaml
      - conf/sim
      - conf/grasp
    outs:
      - runs/demo/episode-000.rrd
      - runs/demo/result.json:
          cache: false
