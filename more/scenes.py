"""Benchmark scenes: the paper's cases when ``../shared`` is present, generated suites otherwise, and
the physics check that makes a generated arrangement adversarial (its target needs a push)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from more.cases import Case, generate_suite, load_dir
from more.grasp.base import GraspEvaluator
from more.sim.world import World

PAPER_CASES = Path(__file__).resolve().parents[2] / "shared" / "paper-cases"
"""Where the paper's case files live when the workplace provides them (never copied into the project)."""


def paper_cases(folder: str = "simple") -> list[Case]:
    """The paper's cases of ``folder`` (``simple`` or ``train``), or [] when they are absent."""
    path = PAPER_CASES / folder
    return load_dir(path) if path.is_dir() else []


def adversarial_filter(world: World, grasp: GraspEvaluator, threshold: float = 0.8) -> Callable[[Case], bool]:
    """A generator ``accept`` check: the arrangement settles without blow-up, keeps every block in
    the workspace, and its target is *not* graspable (best score <= ``threshold``) at the start."""

    def accept(case: Case) -> bool:
        world.load(case)
        if world.blown_up() or world.outside():
            return False
        return grasp.evaluate(world.observe()).score <= threshold

    return accept


def generated_suite(seed: int, n_cases: int, kind: str, world: World, grasp: GraspEvaluator) -> list[Case]:
    """``n_cases`` generated cases; adversarial ones are filtered by ``adversarial_filter``."""
    accept = adversarial_filter(world, grasp) if kind == "adversarial" else None
    return generate_suite(seed, n_cases, kind, accept=accept)
