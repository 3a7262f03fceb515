"""Work for tests whose spawned workers must import it: the dying-worker functions of test_fanout.py and a
counting prior (test_planning_pool.py), in a module of their own so that a
spawned worker imports only this (not torch and the project, as the test module would)."""

from __future__ import annotations

import os


def setup(offset: int) -> int:
    return offset


def work(offset: int, item: int) -> int:
    if item == 3:
        os._exit(9)  # a segfault or the OOM killer, as the caller sees it
    if item == 5:
        raise KeyError("five")
    return item + offset


class CountingPrior:
    """A prior that counts its calls in the process it lives in (the copies in workers count apart)."""

    def __init__(self, inner) -> None:
        self.inner, self.calls = inner, 0

    def score(self, observation, actions):
        self.calls += 1
        return self.inner.score(observation, actions)
