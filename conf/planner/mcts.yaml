# Plain MCTS exactly as the reference behaves (docs/REFERENCE.md §8).
_target_: more.planning.planners.TreePlanner
name: mcts
budget: 50            # N_max iterations per decision
workers: 1            # planning processes: > 1 searches in parallel (one PyBullet world each, started once per run)
search:
  _target_: more.search.SearchConfig
  rules:               # the rule set with its own parameters (more/search/rules.py)
    _target_: more.search.rules.mcts
    c: 2.0             # UCB exploration during search
    top_m: 10          # Q = mean of the best m returns during search
  max_depth: 4        # pushes per branch
  discount: 0.5
  early_stop: true    # first graspable level-1 child (level 2 once the root is fully expanded) ...
  early_after: -1     # ... after this many iterations (-1: at once; 50 for data collection)
