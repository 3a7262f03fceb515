# One trial's rules (more/evaluation/episode.py, EpisodeConfig): the action cap and the grasp threshold.
_target_: more.evaluation.episode.EpisodeConfig
max_actions: 15       # pushes + grasp attempts per trial (the reference has no cap)
grasp_threshold: 0.8  # execute a grasp when the best grasp scores above this (docs/DESIGN.md §6)
disagreement: push  # execution evaluator declines, planning one calls it graspable: push | grasp (its grasp)
