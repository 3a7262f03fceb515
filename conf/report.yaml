# The report (reports/build.py): the paper's tables and figures rebuilt from stage outputs into
# ${out}/REPORT.md (a hand run: runs/manual/report; the report stage: reports/out). Any evaluated suite
# can fill a table: e.g. after
#   python -m pipelines.evaluate planner=more planner.budget=50 cases=dir \
#       cases.path=../shared/paper-cases/simple out=runs/manual/evaluate/paper_simple/more-50   (and mcts, ppn)
# run `python -m reports.build evaluate=runs/manual/evaluate table2.suite=paper_simple`.
defaults:
  - grasp@grasp: analytic        # the tree figure's planning evaluator
  - planner@tree.planner: more   # the tree figure's search
  - cases@figure_case: hard      # the PPN and tree figures use this suite's first case
  - override hydra/job_logging: stdout   # run.dir is the project root: no build.log there
  - _self_

evaluate: runs/evaluate          # <suite>/<planner>-<budget>/episodes.csv
table1:
  suite: hard
  budget: 50                     # the largest evaluated budget when 50 was not run
table2:
  suite: simple
  budget: 50
ablation: runs/ablation.csv
ablate: runs/ablate              # the ablation's runs (the grasp evaluators: grasp-<execution>-<planning>/)
real_eval: runs/real_eval        # Table III: the robot stage's runs (<planner>-<budget>/)
novel: runs/novel                # Table IV: the novel-object runs (<perception>/<planner>-<budget>/)
lifelong: runs/lifelong/rounds.csv   # the lifelong rounds (lifelong_rounds stage)
push_data: runs/push_data
ppn: runs/train_ppn/stage2
ppn_stage1: runs/train_ppn/stage1
gpn: runs/train_gpn
gpn_eval: runs/gpn_eval
params: params.yaml              # the profile that produced the runs (provenance)
tree:
  budget: 10
  seed: 0
out: runs/manual/report   # hand runs; the report stage: reports/out

hydra:
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false
