"""The planning world as the search's transition model (``more.search.TransitionModel``).

A state is a ``SimState`` (world snapshot + its observation); ``step`` restores the snapshot, runs
the push, settles and scores the result with the grasp evaluator. A push is invalid when the
simulator refuses it (start in collision, blow-up) or when *any* block's centre leaves the
workspace, as the reference's ``simulate`` rejects it (reference-facts §5).

With a ``more.planning_pool.SimulationPool`` the model is an ``AsyncTransitionModel``: ``submit``
starts a transition in one of the pool's worker processes, each holding a copy of this planning world,
and the workers also sample the candidates of the states they produce (seeded from ``rng`` here, in
request order), so only tree bookkeeping is left to the searching process.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from more.actions import Push, SamplerConfig, sample_pushes
from more.grasp.base import GraspEvaluator
from more.record import NullRecorder, Recorder
from more.search.types import Step, Transition
from more.sim.observation import Observation
from more.sim.world import Snapshot, World

if TYPE_CHECKING:  # the pool imports this module in its workers
    from more.planning_pool import SimulationPool

TERMINAL_THRESHOLD = 1.0
"""Planning counts a state graspable (terminal, +1) only above this grasp score (DESIGN §6)."""


def reward(q: float, terminal_threshold: float = TERMINAL_THRESHOLD) -> float:
    """r = 0.2 * clip(q, 0, 1) + 1[q > threshold] (reference-facts §8)."""
    return 0.2 * float(np.clip(q, 0.0, 1.0)) + float(q > terminal_threshold)


@dataclass(frozen=True)
class SimState:
    """A planning state: the blocks' exact snapshot and the observation of it; ``candidates`` are
    its push candidates when a pool worker sampled them already (None: sampled on demand)."""

    snapshot: Snapshot
    observation: Observation
    candidates: tuple[Push, ...] | None = None


@dataclass
class PlanningModel:
    """Transition model over a PyBullet ``World`` that holds the same case as the execution world.

    Attributes:
        world: the planning world. grasp: scores states (terminal check and reward).
        rng: shuffles each state's push candidates (reference-facts §6 step 8).
        sampler: push candidate settings. recorder: every simulated state goes on its ``search``
            timeline (a ``NullRecorder`` costs nothing).
        terminal_threshold: grasp score above which a state is graspable.
        simulated: transitions simulated so far (the ``search`` timeline's clock).
        pool: worker processes for ``submit`` (None: serial); ``TreePlanner(workers=N)`` lends its own.
    """

    world: World
    grasp: GraspEvaluator
    rng: np.random.Generator
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    recorder: Recorder | NullRecorder = field(default_factory=NullRecorder)
    terminal_threshold: float = TERMINAL_THRESHOLD
    simulated: int = 0
    pool: SimulationPool | None = None

    @property
    def concurrency(self) -> int:
        """Transitions simulated at once."""
        return 1 if self.pool is None else self.pool.workers

    def root(self, snapshot: Snapshot) -> Step:
        """The search root for the execution world's ``snapshot``."""
        self.world.restore(snapshot)
        return self._step(snapshot, self.world.observe())

    def actions(self, state: SimState) -> list[Push]:
        if state.candidates is not None:
            return list(state.candidates)
        return sample_pushes(state.observation, self.rng, self.sampler)

    def submit(self, transition: Transition) -> Transition | int:
        """Start a transition in the pool (serial: it runs at ``collect``)."""
        if self.pool is None:
            return transition
        t, seed = transition, int(self.rng.integers(2**63))
        return self.pool.submit(self.world.scene(), (t.state.snapshot, t.action, seed, t.expand))

    def collect(self, ticket: Transition | int) -> Step:
        if self.pool is None:
            return self.step(ticket.state, ticket.action)  # type: ignore[union-attr]
        out = self.pool.collect(ticket)  # type: ignore[arg-type]
        self.simulated += 1
        if out.valid:
            self.recorder.log_observation(out.observation, self.simulated, timeline="search", path="search/sim")
        return out

    def cancel(self, ticket: Transition | int) -> None:
        if self.pool is not None:
            self.pool.cancel(ticket)  # type: ignore[arg-type]

    def step(self, state: SimState, action: Push) -> Step:
        world = self.world
        world.restore(state.snapshot)
        out = world.push(*action.to_world(world.workspace))
        self.simulated += 1
        if not out.valid or out.outside:
            return Step(state=None, valid=False)
        obs = world.observe()
        self.recorder.log_observation(obs, self.simulated, timeline="search", path="search/sim")
        return self._step(world.snapshot(), obs)

    def step_sampled(self, snapshot: Snapshot, action: Push, seed: int, expand: bool) -> Step:
        """``step`` from ``snapshot``, with the new state's candidates sampled (shuffled by ``seed``)
        when the search may expand it: a pool worker's job."""
        out = self.step(SimState(snapshot, None), action)  # type: ignore[arg-type]  # step reads the snapshot only
        if not out.valid or out.graspable or not expand:
            return out
        state = out.state
        pushes = tuple(sample_pushes(state.observation, np.random.default_rng(seed), self.sampler))
        return Step(SimState(state.snapshot, state.observation, pushes), out.observation, out.reward, out.graspable)

    def _step(self, snapshot: Snapshot, obs: Observation) -> Step:
        q = self.grasp.evaluate(obs).score
        return Step(SimState(snapshot, obs), obs, reward(q, self.terminal_threshold), q > self.terminal_threshold)
