"""Work functions for tests/test_fanout.py's dying-worker tests, in a module of their own so that a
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
