# Seeded training arrangements for PPN data collection (tight clutter, 5-11 blocks), kept apart
# from the evaluation suites by their seed.
suite: train
_target_: more.world.suites.training_suite
seed: 1
n_cases: 30
min_objects: 5
max_objects: 11
