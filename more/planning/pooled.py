"""The parallel search's transition model: the planning model with its transitions simulated by a
pool of worker processes (``more.planning.pool``), as an ``AsyncTransitionModel``."""

from __future__ import annotations

from dataclasses import dataclass

from more.planning.model import PlanningModel, SimState
from more.planning.pool import SimulationPool
from more.search.types import Step, Transition
from more.world.pushes import Push
from more.world.world import Snapshot


@dataclass
class PooledModel:
    """``model``'s transitions, ``pool.workers`` at a time. Roots and candidates of the root come from
    ``model``; the workers sample the candidates of the states they simulate, each transition with a
    shuffle seed drawn from ``model.rng`` in request order, so the tree depends on the seed and the
    worker count only, never on which worker answers first.

    Attributes:
        model: the serial model (its world, evaluator, sampler, rng, observer and ``simulated`` count).
        pool: the worker processes, built for ``model``'s world (``TreePlanner.pool_for``).
    """

    model: PlanningModel
    pool: SimulationPool

    @property
    def concurrency(self) -> int:
        """Transitions simulated at once."""
        return self.pool.workers

    def root(self, snapshot: Snapshot) -> Step:
        return self.model.root(snapshot)

    def actions(self, state: SimState) -> list[Push]:
        return self.model.actions(state)

    def step(self, state: SimState, action: Push) -> Step:
        return self.model.step(state, action)

    def submit(self, transition: Transition) -> int:
        """Start a transition in a worker; returns the pool's ticket."""
        seed = int(self.model.rng.integers(2**63))
        job = (transition.state.snapshot, transition.action, seed, transition.expand)
        return self.pool.submit(self.model.world.scene(), job)

    def collect(self, ticket: int) -> Step:
        """The worker's answer; a state the episode was in before is pruned here, where the
        episode's memory is (``PlanningModel.repeats``)."""
        out = self.pool.collect(ticket)
        self.model.simulated += 1
        if out.valid and self.model.repeats(out.state.snapshot):
            return Step(state=None, valid=False, fault="repeats_state")
        if out.valid:
            self.model.saw(out.observation)
        return out

    def cancel(self, ticket: int) -> None:
        self.pool.cancel(ticket)
