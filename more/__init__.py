"""MORE: learning-guided Monte Carlo tree search for object retrieval in clutter.

The package does no I/O at import time. Subpackages: ``sim`` (PyBullet world), ``grasp`` (grasp
evaluators), ``search`` (tree search); modules ``cases`` (case files), ``actions`` (push candidates),
``record`` (rerun logging), ``bench`` (benchmarks).
"""

__version__ = "0.1.0"
