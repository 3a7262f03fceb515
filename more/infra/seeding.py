"""Seeds: every random choice of a run follows from its one ``seed`` (DESIGN, determinism), through
per-trial seeds that depend on the work item's name, never on the order or worker that plays it."""

from __future__ import annotations

import zlib


def trial_seed(seed: int, case: str, trial: int) -> int:
    """The seed of one trial: a function of the run's seed, the case's name and the trial index."""
    return (seed * 1_000_003 + zlib.crc32(case.encode()) * 101 + trial) % 2**32
