"""Benchmark scenes: the paper's cases when ``../shared`` is present, generated suites otherwise, and
the physics check that makes a generated arrangement adversarial (its target needs a push)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from more.infra.atomic import write_json
from more.infra.fanout import Fanout
from more.world.analytic_grasp import AnalyticGrasp
from more.world.arrangements import EDGE, EDGE_MARGIN, KINDS, generate_adversarial, generate_case, generate_suite
from more.world.cases import Case, load_dir, save
from more.world.grasp import GraspEvaluator
from more.world.pushes import SamplerConfig, sample_pushes
from more.world.world import World

PAPER_CASES = Path(__file__).resolve().parents[3] / "shared" / "paper-cases"
"""Where the paper's case files live when the workplace provides them (never copied into the project)."""
GENERATOR_VERSION = 3
"""Bump when the generators or the adversarial filter change, so cached suites are regenerated
(2: the filter's simulated grasps put down what they do not hold, issue 16; 3: odd hard cases and
every other training arrangement have their target by the table's edge, issue 28)."""


def paper_cases(folder: str = "simple") -> list[Case]:
    """The paper's cases of ``folder`` (``simple`` or ``train``), or [] when they are absent."""
    return paper_suite(folder) if (PAPER_CASES / folder).is_dir() else []


def adversarial_filter(world: World, grasp: GraspEvaluator, threshold: float = 0.8,
                       orientations: int = 8) -> Callable[[Case], bool]:
    """A generator ``accept`` check: the arrangement settles without blow-up, keeps every block in
    the workspace, its target is *not* graspable by ``grasp`` (best score <= ``threshold``), and no
    simulated grasp frees it either -- at the evaluator's best pose, nor at the target's centre at
    any of ``orientations`` jaw angles. The analytic check alone is conservative (its finger
    footprint is wider than the pads), so without the physical check some "adversarial" targets
    could be grasped straight away."""

    def accept(case: Case) -> bool:
        world.load(case)
        if world.blown_up() or world.outside():
            return False
        obs = world.observe()
        best = grasp.evaluate(obs)
        if best.score > threshold:
            return False
        start = world.snapshot()
        top = float(obs.height[obs.target_mask].max())
        centre = world.positions()[world.target_index, :2]
        tries = [(best.world_xy(world.workspace), best.angle)]
        tries += [(centre, k * math.pi / orientations) for k in range(orientations)]
        for xy, angle in tries:
            world.restore(start)
            if world.grasp(xy, angle, top).success:
                return False
        world.restore(start)
        return True

    return accept


def two_push_filter(world: World, grasp: GraspEvaluator, threshold: float = 0.8,
                    sampler: SamplerConfig | None = None) -> Callable[[Case], bool]:
    """``adversarial_filter``, and no single push frees the target: of the sampler's candidates from
    the start (its order fixed by a constant seed, so a case is accepted or not whatever came before),
    none leaves the target graspable by ``grasp`` (best score above ``threshold``). A case it accepts
    needs at least two pushes, which the adversarial filter alone does not ask (the novel suite's
    MCTS-50 then freed most targets with one push)."""
    base = adversarial_filter(world, grasp, threshold)

    def accept(case: Case) -> bool:
        if not base(case):
            return False
        start = world.snapshot()
        for push in sample_pushes(world.observe(), np.random.default_rng(0), sampler or SamplerConfig()):
            world.restore(start)
            out = world.push(*push.to_world(world.workspace))
            if out.valid and not out.fault and grasp.evaluate(world.observe()).score > threshold:
                return False
        world.restore(start)
        return True

    return accept


def generated_suite(seed: int, n_cases: int, kind: str, world: World, grasp: GraspEvaluator) -> list[Case]:
    """``n_cases`` generated cases; adversarial and simple ones are filtered by ``adversarial_filter``."""
    accept = adversarial_filter(world, grasp) if kind in ("adversarial", "simple") else None
    return generate_suite(seed, n_cases, kind, accept=accept)


@dataclass
class _Generator:
    seed: int
    kind: str
    world: World
    accept: Callable[[Case], bool] | None


def _start_generator(seed: int, kind: str) -> _Generator:
    world = World()
    accept = adversarial_filter(world, AnalyticGrasp()) if kind in ("adversarial", "simple") else None
    return _Generator(seed, kind, world, accept)


def _stop_generator(gen: _Generator) -> None:
    gen.world.close()


def _generate_one(gen: _Generator, index: int) -> Case:
    return generate_case(gen.seed, index, gen.kind, accept=gen.accept)


def generate_filtered(seed: int, n_cases: int, kind: str, workers: int | None = None) -> list[Case]:
    """``generated_suite`` with the analytic filter, its cases shared out over ``workers`` local
    processes (None: one per CPU). Each case depends only on (seed, index) and the filter rebuilds
    its world for every layout, so the suite is the same for any worker count."""
    workers = min(n_cases, workers or os.cpu_count() or 1) if kind != "easy" else 1  # easy: no physics
    with Fanout("local", max(1, workers)).map(_generate_one, range(n_cases), _start_generator, (seed, kind),
                                              _stop_generator, name=lambda i: f"{kind} case {i}") as done:
        by_index = dict(done)
    return [by_index[i] for i in range(n_cases)]


def cases_from_dir(path: str) -> list[Case]:
    """Every ``*.txt`` case of a folder (``cases=dir cases.path=...``)."""
    if not path:
        raise ValueError("cases=dir needs cases.path=<folder of case files>")
    return load_dir(path)


def paper_suite(folder: str = "simple") -> list[Case]:
    """The paper's cases (``cases=paper_simple``); an error naming the folder when it is absent."""
    path = PAPER_CASES / folder
    if not path.is_dir():
        raise FileNotFoundError(f"{path} not found: the paper's cases are read from ../shared when it exists")
    return load_dir(path)


def generated_cases(seed: int, adversarial: int, easy: int, folder: str, simple: int = 0,
                    workers: int | None = None) -> list[Case]:
    """The generated benchmark suites (``cases=hard`` and ``cases=simple`` through ``suite``):
    ``adversarial`` cases filtered by ``adversarial_filter`` with the analytic evaluator (fixed, so
    the suite does not change with the grasp evaluator under test), then ``simple`` ones (filtered
    the same way), then ``easy`` ones, generated on ``workers`` processes (``generate_filtered``).
    Written to ``folder`` as case files with a manifest; a folder already holding this suite is read
    instead of regenerating it, and so is a sibling folder holding more cases of the same one kind
    (case i is the same whatever the count: the robot stage's first 6 hard cases are the hard suite's)."""
    out = Path(folder)
    manifest = {"seed": seed, "adversarial": adversarial, "easy": easy, "generator": GENERATOR_VERSION}
    if simple:
        manifest["simple"] = simple
    mpath = out / "manifest.json"
    if mpath.is_file() and json.loads(mpath.read_text()) == manifest:
        return load_dir(out)
    cached = _cached_prefix(out.parent, manifest)
    if cached is not None:
        return cached
    cases = generate_filtered(seed, adversarial, "adversarial", workers) if adversarial else []
    cases += generate_filtered(seed, simple, "simple", workers) if simple else []
    cases += generate_suite(seed, easy, "easy") if easy else []
    write_suite(out, cases, manifest)
    return cases


def write_suite(out: Path, cases: Sequence[Case], manifest: dict) -> None:
    """``cases`` as the case files of ``out`` (any other case file there removed), then ``manifest``:
    written last, so a folder with a manifest always holds the whole suite."""
    out.mkdir(parents=True, exist_ok=True)
    for stale in out.glob("*.txt"):
        stale.unlink()
    for case in cases:
        save(case, out / f"{case.name}.txt")
    write_json(out / "manifest.json", manifest)


def _cached_prefix(parent: Path, manifest: dict) -> list[Case] | None:
    """The first cases of a cached suite in ``parent`` of the same seed, generator and single kind as
    ``manifest`` with at least as many cases, or None."""
    counts = {k: int(manifest.get(k, 0)) for k in KINDS}
    kinds = [k for k, n in counts.items() if n]
    if len(kinds) != 1 or not parent.is_dir():
        return None
    kind, n = kinds[0], counts[kinds[0]]
    for mpath in sorted(parent.glob("*/manifest.json")):
        other = json.loads(mpath.read_text())
        same = other.get("seed") == manifest["seed"] and other.get("generator") == manifest["generator"]
        if same and int(other.get(kind, 0)) >= n and all(not other.get(k) for k in KINDS if k != kind):
            return load_dir(mpath.parent)[:n]
    return None


def suite(kind: str, n: int, seed: int, folder: str) -> list[Case]:
    """``n`` generated cases of one kind (``cases=hard``: ``adversarial``, ``cases=simple``: ``simple``;
    ``easy`` also works), cached in ``folder`` like ``generated_cases``; case i is the same whatever ``n``."""
    if kind not in KINDS:
        raise ValueError(f"suite kind must be 'adversarial', 'simple' or 'easy', got {kind!r}")
    count = {k: n if kind == k else 0 for k in ("adversarial", "simple", "easy")}
    return generated_cases(seed, count["adversarial"], count["easy"], folder, count["simple"])


def training_suite(seed: int = 1, n_cases: int = 12, min_objects: int = 5, max_objects: int = 11) -> list[Case]:
    """Seeded training arrangements ``train-000``...: tight clutter (``generate_adversarial``) with
    ``min_objects``..``max_objects`` blocks, unfiltered (a switched target is often graspable at once,
    which the episode then simply grasps), every odd one with its target by the table's edge (as the
    hard suite's odd cases: the searches then meet pushes that send blocks off the table, which the
    PPN learns as bad pushes). Arrangement i depends only on (seed, i); keep ``seed`` apart from the
    evaluation suites (``cases=hard`` uses 0)."""
    out = []
    for i in range(n_cases):
        rng = np.random.default_rng([seed, 7919, i])
        n = int(rng.integers(min_objects, max_objects + 1))
        edge = {"edge": EDGE, "margin": EDGE_MARGIN} if i % 2 else {}
        out.append(generate_adversarial(rng, n, name=f"train-{i:03d}", **edge))
    return out
