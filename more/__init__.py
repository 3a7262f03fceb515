"""MORE: learning-guided Monte Carlo tree search for object retrieval in clutter (Huang et al., ICRA 2022).

The package is layered, listed here from the bottom up: a layer imports only layers listed before it,
never one after (``tests/test_layers.py`` checks it). Nothing here does I/O at import time::

    infra/       no robotics: worker processes (dispatch), fan-out over processes or Ray (fanout),
                 atomic writes (atomic), digests of what produced a result (stamp), trial seeds (seeding)
    search/      the tree search, knowing no simulator: what it sees (types), MCTS and MORE as two
                 named rule sets (rules), one serial and parallel driver (driver)
    world/       the simulated tabletop: PyBullet world, blocks, gripper, camera and heightmaps, the
                 one pixel convention (workspace), case files, footprints, generators and suites,
                 push candidates, the grasp-evaluator interface and the analytic evaluator
    viz/         rerun recordings: recorders, drawing, tree layout, viewer blueprint, no telemetry
    planning/    the planning world as the search's transition model (model), its pooled variant over
                 worker processes (pooled, pool), the planners an episode asks for a push (planners)
    learning/    the grasp network (gpn/) and the push network (ppn/): nets, data, labels, training,
                 their use as grasp evaluator and as prior; the shared ResNet-FPN and checkpoints
    evaluation/  one trial (episode), trials over suites (trials), metrics and results, search trees
                 collected as PPN data (collect), the grasp-evaluator comparison, the lifelong loop,
                 benchmarks
    robot/       the robot stage: robot interface, safety envelope, simulated reality, perception,
                 planning on perception, UR5e backend with its calibration

``more.cases`` and ``more.bench`` are the names docs/DESIGN.md §4's contracts use (the case API and
``python -m more.bench``); they stand for ``more.world.cases`` and ``more.evaluation.bench``.
Entry points (Hydra, one per DVC stage) live in ``pipelines/``, report scripts in ``reports/``.
"""

__version__ = "0.1.0"
