"""MORE: learning-guided Monte Carlo tree search for object retrieval in clutter (Huang et al., ICRA 2022).

The package is layered: ``LAYERS`` below is the map, bottom up, each layer with what it holds and
the layers it may import (``tests/test_layers.py`` checks every import against it; the docs point
here). Nothing here does I/O at import time.

``more.cases`` and ``more.bench`` are the names docs/DESIGN.md §4's contracts use (the case API and
``python -m more.bench``); they stand for ``more.world.cases`` and ``more.evaluation.bench``.
Entry points (Hydra, one per DVC stage) live in ``pipelines/``, report scripts in ``reports/``.
"""

__version__ = "0.1.0"

LAYERS: dict[str, tuple[frozenset[str], str]] = {
    "infra": (frozenset(),
              "no robotics: worker processes (dispatch), fan-out over processes or Ray (fanout), atomic "
              "writes (atomic), digests of what produced a result (stamp), trial seeds (seeding)"),
    "search": (frozenset(),
               "the tree search, knowing no simulator: what it sees (types), MCTS and MORE as rule-set values "
               "(rules), a search's settings (config), one serial and parallel driver (driver)"),
    "world": (frozenset({"infra"}),
              "the simulated tabletop: PyBullet world, blocks, gripper, camera model and frames, rendering, "
              "heightmaps, the one pixel convention (workspace), case files, footprints, generators and "
              "suites, push candidates, the grasp-evaluator interface and the analytic evaluator"),
    "viz": (frozenset({"infra", "world"}),
            "rerun recordings: recorders, drawing, tree layout, viewer blueprint, no telemetry"),
    "planning": (frozenset({"infra", "search", "world"}),
                 "the planning world as the search's transition model (model), its pooled variant over worker "
                 "processes (pooled, pool), the planners an episode asks for a push (planners)"),
    "learning": (frozenset({"infra", "search", "world"}),
                 "the grasp network (gpn/) and the push network (ppn/): nets, data, losses, metrics, training, "
                 "their use as grasp evaluator and as prior; the shared ResNet-FPN and checkpoints"),
    "evaluation": (frozenset({"infra", "search", "world", "viz", "planning", "learning"}),
                   "one trial and what it is played with (episode), trials over suites (trials), metrics and "
                   "results, search trees collected as PPN data (collect), the grasp-evaluator comparison, the "
                   "lifelong loop, benchmarks"),
    "robot": (frozenset({"infra", "search", "world", "viz", "planning", "learning", "evaluation"}),
              "the robot stage: robot interface, safety envelope, simulated reality, perception, planning on "
              "perception, UR5e backend with its calibration"),
}
"""The layer map, bottom up: package -> (the layers it may import besides itself, what it holds)."""
