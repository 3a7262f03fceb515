# MORE (docs/REFERENCE.md §9): the same search with the trained PPN as prior: C = 0, Q_guide over the
# best 3 returns (+ a placeholder 0) and the prior, expansion in the prior's order, greedy rollouts,
# final choice Q_best = prior + max return over simulated pushes, early stop always on; widening
# when a budget finds no grasp within two pushes.
_target_: more.planning.planners.TreePlanner
name: more
budget: 10            # N_max iterations per decision (the paper's MORE-10/20/50)
workers: 1            # planning processes: > 1 searches in parallel (one PyBullet world each, started once per run)
search:
  _target_: more.search.SearchConfig
  rules:               # the rule set with its own parameters (more/search/rules.py)
    _target_: more.search.rules.more
    top_m: 3           # Q_guide over the best 3 returns; no exploration term (the paper's C = 0)
  max_depth: 2        # pushes per branch: the reference code's 2 produced the paper's numbers (paper text: 3)
  discount: 0.5
  prior_max: 1.2      # eta: priors clipped to [0, 1.2]
  early_stop: true
  early_after: -1
  widen_below: 0.5    # no graspable state within two pushes after `budget` iterations: search `budget` more,
  max_budget: 50      # ... up to 50 in all (issue 28: MORE-10 stuck at the action cap; docs/DESIGN.md §6)
prior:
  _target_: more.learning.ppn.prior.PPNPrior
  model_dir: runs/train_ppn/stage2   # a train_ppn output folder (model.json + model.pt)
  device: ${oc.select:device,auto}   # the root config's device (auto | cpu | cuda)
