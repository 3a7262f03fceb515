"""Planners: choose the push to execute from the execution world's state.

``TreePlanner`` runs ``more.search`` on the planning world (the rule set ``search.rules`` holds:
MCTS, or MORE with a prior; in parallel over ``PooledModel`` with ``workers`` > 1);
``PPNPlanner`` searches nothing and executes the push its prior scores best (docs/REFERENCE.md §11).
Configured by ``conf/planner/*.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from more.planning.forecast import risks_target
from more.planning.model import PlanningModel
from more.planning.pool import SimulationPool, WorkerSpec
from more.planning.pooled import PooledModel
from more.search import SearchConfig, SearchResult, search
from more.search.types import Node, Prior, SearchStats, Step
from more.world.observation import Observation
from more.world.pushes import sample_pushes
from more.world.world import Snapshot


class Planner(Protocol):
    """What the episode runner calls once per push decision."""

    name: str
    budget: int

    def plan(self, model: PlanningModel, snapshot: Snapshot, rng: np.random.Generator,
             observation: Observation) -> SearchResult:
        """The push to execute from the execution world's ``snapshot``, observed as ``observation``."""
        ...


@dataclass
class TreePlanner:
    """Tree search over the planning world.

    Attributes:
        name: planner name in CSVs (``mcts``).
        budget: N_max iterations per decision.
        search: the rest of the search settings (``budget`` here overrides ``search.budget``).
        prior: action prior (MORE's PPN); None = uniform.
        workers: planning processes; > 1 searches in parallel (``more.search.driver``) with a
            ``SimulationPool`` started at the first decision and kept until ``close``.
    """

    name: str = "mcts"
    budget: int = 50
    search: SearchConfig = field(default_factory=SearchConfig)
    prior: Prior | None = None
    workers: int = 1

    def __post_init__(self) -> None:
        if self.search.budget != self.budget:
            self.search = replace(self.search, budget=int(self.budget))
        if int(self.workers) < 1:
            raise ValueError(f"planner.workers must be >= 1, got {self.workers}")
        self._pool: SimulationPool | None = None

    def plan(self, model: PlanningModel, snapshot: Snapshot, rng: np.random.Generator,
             observation: Observation | None = None) -> SearchResult:
        """Search from ``snapshot`` (re-observed in the planning world); ``rng`` drives random rollouts."""
        searched = PooledModel(model, self.pool_for(model)) if self.workers > 1 else model
        return search(searched, model.root(snapshot), self.search, rng, self.prior)

    def pool_for(self, model: PlanningModel) -> SimulationPool:
        """The planning workers for ``model``'s world, evaluator and sampler: started on first use (or
        when those change), then kept for every later decision."""
        prior = self.prior if self.search.rules.uses_prior else None  # scored in the workers
        spec = WorkerSpec(model.world.config, model.grasp, model.sampler, model.terminal_threshold, prior)
        if self._pool is None or self._pool.spec != spec:  # evaluators compare by identity: one per run
            self.close()
            self._pool = SimulationPool(spec, int(self.workers))
        return self._pool

    def close(self) -> None:
        """Stop the planning workers (a no-op when serial)."""
        if self._pool is not None:
            self._pool.close()
            self._pool = None

    def __getstate__(self) -> dict:
        state = dict(self.__dict__)
        state["_pool"] = None  # processes stay with their owner; a copy starts its own
        return state


@dataclass
class PPNPlanner:
    """The PPN-only baseline: sample the candidates of the observed state and execute the best-scored
    one that passes three checks that cost no simulation: its fingers can start where it starts
    (``World.push_can_start``, one collision query in the planning world), it was not executed
    before in this episode (``EpisodeMemory.repeated``: a deterministic policy would otherwise
    repeat a push that changed nothing, or alternate two that undo each other, until the action
    cap), and it is not forecast to carry the target
    off the table (``more.planning.forecast``). When every candidate that can start is forecast
    risky, the best of them is executed all the same (a push that may fail beats none).
    ``SearchResult.root`` holds the candidates as unexpanded children with their priors (visits 0),
    for recordings; the ones the checks dropped are in ``root.pruned`` with their reason.

    Attributes:
        prior: scores the candidates (``more.learning.ppn.prior.PPNPrior``).
        name: ``ppn``. budget: 0 (nothing is searched; kept for the CSV columns).
    """

    prior: Prior
    name: str = "ppn"
    budget: int = 0

    def plan(self, model: PlanningModel, snapshot: Snapshot, rng: np.random.Generator,
             observation: Observation) -> SearchResult:
        pushes = sample_pushes(observation, rng, model.sampler)
        root = Node(step=Step(state=None, observation=observation), depth=0)
        if not pushes:
            return SearchResult(None, 0.0, root, SearchStats(0, 0, 0, 1, False, 0))
        values = np.asarray(self.prior.score(observation, pushes), float)
        for k, (push, v) in enumerate(zip(pushes, values, strict=True)):
            root.children[push] = Node(step=Step(state=None), depth=1, action=push, parent=root, prior=float(v),
                                       uid=f"r.{k}")
        chosen = self._choose(model, snapshot, observation, pushes, values, root.pruned)
        stats = SearchStats(0, 0, 0, len(pushes) + 1, False, 1)
        if chosen is None:
            return SearchResult(None, 0.0, root, stats)
        return SearchResult(pushes[chosen], float(values[chosen]), root, stats, (pushes[chosen],))

    @staticmethod
    def _choose(model: PlanningModel, snapshot: Snapshot, observation: Observation, pushes: list,
                values: np.ndarray, pruned: dict) -> int | None:
        """The index of the push to execute (class docstring); ``pruned`` gets every dropped one."""
        world = model.world
        world.restore(snapshot)
        risky: list[int] = []
        for k in np.argsort(-values, kind="stable"):  # ties: the sampler's (shuffled) order
            push = pushes[int(k)]
            if model.memory is not None and model.memory.repeated(push):
                pruned[push] = "repeats_push"
            elif not world.push_can_start(*push.to_world(world.workspace)):
                pruned[push] = "start_in_collision"
            elif risks_target(push, observation):
                pruned[push] = "risks_target"
                risky.append(int(k))
            else:
                return int(k)
        return risky[0] if risky else None
