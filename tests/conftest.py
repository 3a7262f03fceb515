"""Shared fixtures: real PyBullet worlds, small grasp data sets and the paper's case files when
``../shared`` exists."""

from __future__ import annotations

from pathlib import Path

import pytest

import pipelines  # noqa: F401 -- registers the configs' resolver for tests that compose them
from more.world.suites import PAPER_CASES
from more.world.world import World


@pytest.hookimpl(tryfirst=True)  # before xdist's loadgroup reads the marks
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """The tests on the tiny pipeline (tests/test_pipeline.py's ``tiny`` fixture, the suite's longest
    chain: minutes of stages, then the README's commands) go first and as one xdist group: under
    `make test`'s two workers (``-n 2 --dist loadgroup``) one worker runs that chain while the other
    takes the rest of the suite, test by test, and the first to finish helps with what is left."""
    tiny = [item for item in items if "tiny" in getattr(item, "fixturenames", ())]
    for item in tiny:
        item.add_marker(pytest.mark.xdist_group("tiny"))
    items[:] = tiny + [item for item in items if item not in tiny]


@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


def grasp_data(tmp_path_factory: pytest.TempPathFactory, world: World, name: str, scenes: int, seed: int,
               trials: int) -> Path:
    """A folder of ``scenes`` collected grasp scenes of 6 blocks, ``trials`` grasps each (``collect``)."""
    from more.learning.gpn.data import CollectConfig, collect  # torch: only the tests that need it

    folder = tmp_path_factory.mktemp(name)
    collect(folder, scenes, seed=seed, config=CollectConfig(objects=6, trials=trials), world=world, progress=False)
    return folder


def paper_files(folder: str) -> list:
    """The paper's case files of ``folder``; tests using them skip when ``../shared`` is absent."""
    path = PAPER_CASES / folder
    return sorted(path.glob("*.txt")) if path.is_dir() else []


def require(files: list) -> None:
    if not files:
        pytest.skip(f"{PAPER_CASES} absent")
