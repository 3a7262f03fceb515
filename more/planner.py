"""Planners: choose the push to execute from the execution world's state.

``TreePlanner`` runs ``more.search`` on the planning world (MCTS; MORE once a prior is given).
Configured by ``conf/planner/*.yaml``.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from more.planning import PlanningModel
from more.search import SearchConfig, SearchResult, search
from more.search.types import Prior
from more.sim.world import Snapshot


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

    def plan(self, model: PlanningModel, snapshot: Snapshot, rng: np.random.Generator) -> SearchResult:
        """Search from ``snapshot``; ``rng`` drives random rollouts."""
        return search(model, model.root(snapshot), self.search, rng, self.prior)
