"""Micro-benchmarks of the foundation (docs/DESIGN.md §4 contract): ``python -m more.bench [--only NAME]``.

Prints one ``name: value unit`` line per benchmark, the median over >= 50 repetitions, on the
paper-case scenes (generated scenes when ``../shared`` is absent); ``mcts50_decision_s`` on the
generated adversarial suite, and ``parallel_speedup_2w`` (serial / 2-worker MCTS-50 decision time)
on the same decisions. Progress is logged (``logging``; to stderr when run as the command).
"""

from __future__ import annotations

import argparse
import logging
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from more.planning.model import PlanningModel
from more.planning.planners import TreePlanner
from more.search import MORE, SearchConfig
from more.world.analytic_grasp import AnalyticGrasp
from more.world.arrangements import generate_suite
from more.world.cases import Case
from more.world.pushes import sample_pushes
from more.world.suites import generated_cases, paper_cases
from more.world.world import World

log = logging.getLogger(__name__)

REPS = 60
SUITE_DIR = Path("runs/cases/generated-s0-a22-e0")
"""The generated adversarial suite of ``cases=hard`` (default seed), shared with evaluations."""


def scenes() -> list[Case]:
    """The paper's simple and train cases, or a generated suite of the same kinds."""
    cases = paper_cases("simple") + paper_cases("train")
    return cases or generate_suite(0, 10, "easy") + generate_suite(0, 30, "adversarial")


def _median_ms(samples: list[float]) -> float:
    return 1000 * statistics.median(samples)


def _timed(fn: Callable[[], object]) -> float:
    t = time.perf_counter()
    fn()
    return time.perf_counter() - t


def _cycle(world: World, cases: list[Case], reps: int):
    """Yield (case index, observation) over ``reps`` loads that cycle through ``cases``."""
    for k in range(reps):
        world.load(cases[k % len(cases)])
        yield k, world.observe()


def bench_push(world: World, cases: list[Case]) -> float:
    """restore + push (a sampled candidate) + settle + observe, ms."""
    rng = np.random.default_rng(0)
    out = []
    for _, obs in _cycle(world, cases, REPS):
        pushes = sample_pushes(obs, rng)
        if not pushes:
            continue
        snap = world.snapshot()
        push = pushes[0]

        def once(push=push, snap=snap):
            world.restore(snap)
            world.push(*push.to_world(world.workspace))
            world.observe()

        out.append(_timed(once))
    return _median_ms(out)


def bench_observe(world: World, cases: list[Case]) -> float:
    return _median_ms([_timed(world.observe) for _ in _cycle(world, cases, REPS)])


def bench_sample(world: World, cases: list[Case]) -> float:
    rng = np.random.default_rng(0)
    return _median_ms([_timed(lambda obs=obs: sample_pushes(obs, rng)) for _, obs in _cycle(world, cases, REPS)])


def bench_grasp_check(world: World, cases: list[Case]) -> float:
    grasp = AnalyticGrasp()
    return _median_ms([_timed(lambda obs=obs: grasp.evaluate(obs)) for _, obs in _cycle(world, cases, REPS)])


_DECISIONS: dict[tuple[str, int], list[float]] = {}
"""Decision seconds by (rules, worker count), measured once per process."""
TRAINED_PPN = Path("runs/train_ppn/stage2")
"""MORE's prior in the benchmarks: this trained PPN when present, else an untrained ``ppn_state``."""


def _more_prior():
    import torch  # noqa: PLC0415

    from more.learning.backbone import fuse_batchnorm  # noqa: PLC0415
    from more.learning.ppn.net import build_ppn  # noqa: PLC0415
    from more.learning.ppn.prior import PPNPrior  # noqa: PLC0415

    if (TRAINED_PPN / "model.pt").is_file():
        log.info("MORE's prior: %s", TRAINED_PPN)
        return PPNPrior(TRAINED_PPN, device="cpu")
    log.info("MORE's prior: an untrained ppn_state (no %s)", TRAINED_PPN)
    torch.manual_seed(0)
    return PPNPrior(model=fuse_batchnorm(build_ppn("ppn_state").eval()).to(memory_format=torch.channels_last))


def _planner(rules: str, workers: int, prior) -> TreePlanner:
    if rules == "mcts":
        return TreePlanner(budget=50, workers=workers)
    search = SearchConfig(rules=MORE, max_depth=2)  # conf/planner/more.yaml
    return TreePlanner(name="more", budget=50, search=search, prior=prior, workers=workers)


def _decisions(world: World, rules: str, workers: int) -> list[float]:
    """One ``rules``-50 decision (seconds) from the start state of each generated adversarial case, for
    three seeds: 66 decisions, serial and with 2 planning workers in turn, so that both see the same
    machine (this VM's speed drifts by 20 % within minutes). The workers start before the first
    decision is timed (once per run)."""
    if (rules, workers) not in _DECISIONS:
        suite = generated_cases(0, 22, 0, str(SUITE_DIR))
        prior = _more_prior() if rules == "more" else None
        planners = {w: _planner(rules, w, prior) for w in (1, 2)}
        grasp = AnalyticGrasp()
        out: dict[int, list[float]] = {1: [], 2: []}
        with World(world.config) as planning:
            planners[2].pool_for(PlanningModel(planning, grasp, np.random.default_rng(0)))
            for seed in range(3):
                for case in suite:
                    world.load(case)
                    planning.load(case)
                    obs = world.observe()
                    for w, planner in planners.items():
                        model = PlanningModel(planning, grasp, np.random.default_rng(seed))
                        out[w].append(_timed(lambda m=model, p=planner, s=seed, o=obs: p.plan(
                            m, world.snapshot(), np.random.default_rng(s), o)))
        planners[2].close()
        _DECISIONS.update({(rules, w): v for w, v in out.items()})
    return _DECISIONS[(rules, workers)]


def bench_mcts50_decision(world: World, cases: list[Case]) -> float:
    """Median serial MCTS-50 decision, seconds (``_decisions``)."""
    return statistics.median(_decisions(world, "mcts", 1))


def _speedup(world: World, rules: str) -> float:
    serial, parallel = _decisions(world, rules, 1), _decisions(world, rules, 2)
    log.info("%s-50 decision: serial median %.2f s, 2 workers %.2f s", rules.upper(), statistics.median(serial),
             statistics.median(parallel))
    return sum(serial) / sum(parallel)


def bench_parallel_speedup_2w(world: World, cases: list[Case]) -> float:
    """Decision throughput of MCTS-50 with ``planner.workers=2`` over the serial search: the same 66
    decisions' total serial seconds / total 2-worker seconds (the searches differ in their random
    rollouts and candidate orders, so they are compared over the suite, not decision by decision)."""
    return _speedup(world, "mcts")


def bench_more50_speedup_2w(world: World, cases: list[Case]) -> float:
    """The same for MORE-50, whose workers also score the states they simulate with the PPN."""
    return _speedup(world, "more")


def _bench_gpn(name: str, world: World, cases: list[Case], reps: int) -> float:
    import torch  # noqa: PLC0415

    from more.learning.gpn.evaluator import GPNGrasp  # noqa: PLC0415
    from more.learning.gpn.net import build_gpn  # noqa: PLC0415

    torch.manual_seed(0)
    grasp = GPNGrasp.from_module(build_gpn(name), post_checks=True, device="cpu")
    return _median_ms([_timed(lambda obs=obs: grasp.evaluate(obs)) for _, obs in _cycle(world, cases, reps)])


def bench_gpn_state(world: World, cases: list[Case]) -> float:
    """CPU default GPN (gpn_fast): all 16 orientations of one state + post-checks, ms."""
    return _bench_gpn("gpn_fast", world, cases, REPS)


def bench_gpn_paper_state(world: World, cases: list[Case]) -> float:
    """The paper's GPN (16 rotated ResNet-18 forwards in one batch) on this CPU, ms; 10 states."""
    return _bench_gpn("gpn_paper", world, cases, 10)


def _bench_ppn(name: str, world: World, cases: list[Case], reps: int) -> float:
    import torch  # noqa: PLC0415

    from more.learning.backbone import fuse_batchnorm  # noqa: PLC0415
    from more.learning.ppn.net import build_ppn  # noqa: PLC0415
    from more.learning.ppn.prior import PPNPrior  # noqa: PLC0415

    torch.manual_seed(0)  # as more.learning.ppn.prior.load_model prepares a trained one:
    model = fuse_batchnorm(build_ppn(name).eval()).to(memory_format=torch.channels_last)
    prior = PPNPrior(model=model)
    rng = np.random.default_rng(0)
    states = [(obs, sample_pushes(obs, rng)) for _, obs in _cycle(world, cases, reps)]
    prior.score(*states[0])  # first call pays oneDNN's kernel selection
    return _median_ms([_timed(lambda s=s: prior.score(*s)) for s in states])


def bench_ppn_state(world: World, cases: list[Case]) -> float:
    """CPU default PPN (ppn_state): every candidate push of one state (the state's input, one forward,
    each candidate's read-out), ms."""
    return _bench_ppn("ppn_state", world, cases, REPS)


def bench_ppn_paper_state(world: World, cases: list[Case]) -> float:
    """The paper's PPN (a ResNet-34-FPN forward at 320 per candidate, one batch) on this CPU, ms; 10 states."""
    return _bench_ppn("ppn_paper", world, cases, 10)


def bench_snapshot_restore(world: World, cases: list[Case]) -> float:
    out = []
    for _ in _cycle(world, cases, REPS):
        out.append(_timed(lambda: world.restore(world.snapshot())))
    return _median_ms(out)


BENCHES: dict[str, Callable[[World, list[Case]], float]] = {
    "push_ms": bench_push,
    "observe_ms": bench_observe,
    "sample_ms": bench_sample,
    "grasp_check_ms": bench_grasp_check,
    "snapshot_restore_ms": bench_snapshot_restore,
    "gpn_state_ms": bench_gpn_state,
    "gpn_paper_state_ms": bench_gpn_paper_state,
    "ppn_state_ms": bench_ppn_state,
    "ppn_paper_state_ms": bench_ppn_paper_state,
    "mcts50_decision_s": bench_mcts50_decision,
    "parallel_speedup_2w": bench_parallel_speedup_2w,
    "more50_speedup_2w": bench_more50_speedup_2w,
}
UNITS = {"parallel_speedup_2w": "x", "more50_speedup_2w": "x"}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m more.bench", description=__doc__.splitlines()[0])
    ap.add_argument("--only", choices=sorted(BENCHES), action="append", help="run just this benchmark (repeatable)")
    args = ap.parse_args(argv)
    # progress to stderr as "[bench] ...", the contract's result lines alone on stdout
    logging.basicConfig(format="[%(module)s] %(message)s", level=logging.INFO, stream=sys.stderr)
    cases = scenes()
    world = World()
    try:
        for name in args.only or list(BENCHES):
            log.info("%s on %d scenes ...", name, len(cases))
            value = BENCHES[name](world, cases)
            # the contract's result line: stdout, not a log
            print(f"{name}: {value:.3f} {UNITS.get(name, name.rsplit('_', 1)[1])}", flush=True)
    finally:
        world.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
