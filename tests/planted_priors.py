"""Priors with a known preference, for tests that run the evaluate CLI with them (``planner.prior.
_target_=planted_priors.<name>``, this folder on PYTHONPATH): what the planner then chooses is known.
Both take the keys of conf/planner's ``prior`` node (``model_dir``, ``device``)."""

from __future__ import annotations

import numpy as np

VALUE_MAX = 1.2  # eta: the PPN's values lie in [0, 1.2] (more.learning.ppn.labels.VALUE_MAX)


class InvertedPPN:
    """The trained PPN's ranking turned over: ``1.2 - value``, so its best push is ranked last."""

    def __init__(self, model_dir: str, device: str = "cpu") -> None:
        from more.learning.ppn.prior import PPNPrior  # noqa: PLC0415

        self.inner = PPNPrior(model_dir, device=device)

    def score(self, observation, actions) -> np.ndarray:
        return VALUE_MAX - np.asarray(self.inner.score(observation, actions), float)


def corner_choice(actions, corner) -> int:
    """The index of the push whose start pixel is nearest ``corner`` (row, col), ties by start then end."""
    return min(range(len(actions)), key=lambda k: ((actions[k].start[0] - corner[0]) ** 2
                                                   + (actions[k].start[1] - corner[1]) ** 2,
                                                   tuple(actions[k].start), tuple(actions[k].end)))


class CornerPrior:
    """1.2 for the push that starts nearest ``corner`` (``corner_choice``), 0 for every other: the one
    push a planner that follows its prior must choose. ``model_dir`` and ``device`` are ignored."""

    def __init__(self, corner=(0, 0), model_dir: str | None = None, device: str | None = None) -> None:
        self.corner = (int(corner[0]), int(corner[1]))

    def score(self, observation, actions) -> np.ndarray:
        values = np.zeros(len(actions))
        if len(actions):
            values[corner_choice(actions, self.corner)] = VALUE_MAX
        return values
