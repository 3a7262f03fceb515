"""Planners: choose the push to execute from the execution world's state.

``TreePlanner`` runs ``more.search`` on the planning world (MCTS; MORE once a prior is given);
``PPNPlanner`` searches nothing and executes the push its prior scores best (reference-facts §11).
Configured by ``conf/planner/*.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Protocol

import numpy as np

from more.actions import sample_pushes
from more.planning import PlanningModel
from more.search import SearchConfig, SearchResult, search
from more.search.types import Node, Prior, SearchStats, Step
from more.sim.observation import Observation
from more.sim.world import Snapshot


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
        prior: action prior; None = uniform (plain MCTS).
    """

    name: str = "mcts"
    budget: int = 50
    search: SearchConfig = field(default_factory=SearchConfig)
    prior: Prior | None = None

    def __post_init__(self) -> None:
        if self.search.budget != self.budget:
            self.search = replace(self.search, budget=int(self.budget))

    def plan(self, model: PlanningModel, snapshot: Snapshot, rng: np.random.Generator,
             observation: Observation | None = None) -> SearchResult:
        """Search from ``snapshot`` (re-observed in the planning world); ``rng`` drives random rollouts."""
        return search(model, model.root(snapshot), self.search, rng, self.prior)


@dataclass
class PPNPlanner:
    """The PPN-only baseline: sample the candidates of the observed state and take the best-scored one.
    No planning world is touched; ``SearchResult.root`` holds the candidates as unexpanded children
    with their priors (visits 0), for recordings.

    Attributes:
        prior: scores the candidates (``more.push.prior.PPNPrior``).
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
        best = int(np.argmax(values))  # ties: the first candidate in the sampler's (shuffled) order
        return SearchResult(pushes[best], float(values[best]), root, SearchStats(0, 0, 0, len(pushes) + 1, False, 1),
                            (pushes[best],))
