"""Shared fixtures: real PyBullet worlds and the paper's case files when ``../shared`` exists."""

from __future__ import annotations

import pytest

import pipelines  # noqa: F401 -- registers the configs' resolver for tests that compose them
from more.world.suites import PAPER_CASES
from more.world.world import World


@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


def paper_files(folder: str) -> list:
    """The paper's case files of ``folder``; tests using them skip when ``../shared`` is absent."""
    path = PAPER_CASES / folder
    return sorted(path.glob("*.txt")) if path.is_dir() else []


def require(files: list) -> None:
    if not files:
        pytest.skip(f"{PAPER_CASES} absent")
