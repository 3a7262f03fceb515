"""What an episode remembers between its decisions, so that no planner goes round in circles.

Every state the execution world reached (the start and the result of each executed push) is kept
as its block positions, and every push executed from each of them. The planning model prunes a
simulated push whose result is the scene it started from (``no_change``) or a state the episode
was in before (``repeats_state``); the PPN baseline, which simulates nothing, never executes again
a push it executed in this episode (within ``REPEAT_PX``, from any scene): measured on the hard
suite, a deterministic policy otherwise alternates two pushes that undo each other, A B A' B' ...,
through scenes a few millimetres apart, until the action cap (issue 28). Two scenes are the same
when every block's centre is within ``SAME_SCENE_M`` of where it was: below what a 10 cm push moves
a block it touches and above the settling jitter of blocks it did not touch.
"""

from __future__ import annotations

from collections.abc import Hashable
from dataclasses import dataclass, field

import numpy as np

SAME_SCENE_M = 0.003
"""Largest displacement of any block centre (metres) at which two scenes count as the same."""
REPEAT_PX = 6.0
"""Pushes whose starts and ends are within this many pixels (12 mm) of each other repeat each other."""


def same_scene(a: np.ndarray, b: np.ndarray, tolerance: float = SAME_SCENE_M) -> bool:
    """Whether the ``[n, 3]`` block positions ``a`` and ``b`` are the same scene."""
    return a.shape == b.shape and bool(np.all(np.linalg.norm(a - b, axis=1) <= tolerance))


@dataclass
class EpisodeMemory:
    """The executed states of one episode and the pushes executed from each.

    Attributes:
        states: ``[n, 3]`` block positions of every state the execution world was in, in order.
        executed: per state, the pushes executed from it.
    """

    states: list[np.ndarray] = field(default_factory=list)
    executed: list[list[Hashable]] = field(default_factory=list)

    def visit(self, positions: np.ndarray) -> None:
        """The execution world is now in ``positions`` (a state already remembered is not added twice)."""
        if self.index(positions) is None:
            self.states.append(np.array(positions, dtype=float))
            self.executed.append([])

    def executing(self, positions: np.ndarray, push: Hashable) -> None:
        """``push`` is executed from ``positions``."""
        self.visit(positions)
        self.executed[self.index(positions)].append(push)

    def index(self, positions: np.ndarray) -> int | None:
        """The remembered state that ``positions`` is the same scene as (None: a new scene)."""
        return next((k for k, s in enumerate(self.states) if same_scene(s, positions)), None)

    def repeats(self, positions: np.ndarray) -> bool:
        """Whether ``positions`` is a state the episode was in before."""
        return self.index(positions) is not None

    def tried(self, positions: np.ndarray, push: Hashable) -> bool:
        """Whether ``push`` was executed before from this same scene."""
        k = self.index(positions)
        return k is not None and push in self.executed[k]

    def repeated(self, push: Hashable, pixels: float = REPEAT_PX) -> bool:
        """Whether a push with start and end within ``pixels`` of ``push``'s (``start``, ``end``:
        heightmap pixels) was executed before in this episode, from any scene."""
        a = np.array([*push.start, *push.end], float)
        return any(np.abs(a - np.array([*q.start, *q.end], float)).max() <= pixels
                   for pushes in self.executed for q in pushes)
