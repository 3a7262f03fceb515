"""The planning world as the search's transition model (``more.search.TransitionModel``), serial.

A state is a ``SimState`` (world snapshot + its observation); ``step`` restores the snapshot, runs
the push, settles and scores the result with the grasp evaluator. A push is invalid when the one
push rule (``more.world.push_rule``) calls it faulty (refused, blew up, sent a block off the table),
when it changed nothing (``no_change``), or when its result is a state the episode was in before
(``repeats_state``, ``more.planning.memory``). The parallel search's model, transitions simulated by
worker processes, is ``more.planning.pooled.PooledModel``.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from more.planning.memory import EpisodeMemory, same_scene
from more.search.types import Prior, Step
from more.world.grasp import GraspEvaluator
from more.world.observation import Observation
from more.world.pushes import Push, SamplerConfig, sample_pushes
from more.world.world import Snapshot, World

TERMINAL_THRESHOLD = 1.0
"""Planning counts a state graspable (terminal, +1) only above this grasp score (docs/DESIGN.md §6)."""


def reward(q: float, terminal_threshold: float = TERMINAL_THRESHOLD) -> float:
    """r = 0.2 * clip(q, 0, 1) + 1[q > threshold] (docs/REFERENCE.md §8)."""
    return 0.2 * float(np.clip(q, 0.0, 1.0)) + float(q > terminal_threshold)


@dataclass(frozen=True)
class SimState:
    """A planning state: the blocks' exact snapshot and the observation of it; ``candidates`` are
    its push candidates when a pool worker sampled them already (None: sampled on demand)."""

    snapshot: Snapshot
    observation: Observation
    candidates: tuple[Push, ...] | None = None


Observer = Callable[[Observation, int], None]
"""Sees every state the planning world simulates, with the transitions simulated so far (recordings)."""


@dataclass
class PlanningModel:
    """Transition model over a PyBullet ``World`` that holds the same case as the execution world.

    Attributes:
        world: the planning world. grasp: scores states (terminal check and reward).
        rng: shuffles each state's push candidates (docs/REFERENCE.md §6 step 8).
        sampler: push candidate settings.
        terminal_threshold: grasp score above which a state is graspable.
        observer: called with every valid simulated state (None: nobody watches).
        prior: scores the candidates ``simulate`` samples (a planning worker's; None: the search
            asks its own prior).
        simulated: transitions simulated so far.
        memory: the episode's executed states (None: no state is pruned as a repeat).
    """

    world: World
    grasp: GraspEvaluator
    rng: np.random.Generator
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    terminal_threshold: float = TERMINAL_THRESHOLD
    observer: Observer | None = None
    prior: Prior | None = None
    simulated: int = 0
    memory: EpisodeMemory | None = None

    def root(self, snapshot: Snapshot) -> Step:
        """The search root for the execution world's ``snapshot``. Never terminal: a search is only
        asked for where the episode chose not to grasp, so it must find a push even when this
        evaluator would call the state graspable (an execution evaluator that disagrees)."""
        self.world.restore(snapshot)
        return dataclasses.replace(self._step(snapshot, self.world.observe()), graspable=False)

    def actions(self, state: SimState) -> list[Push]:
        if state.candidates is not None:
            return list(state.candidates)
        return sample_pushes(state.observation, self.rng, self.sampler)

    def step(self, state: SimState, action: Push) -> Step:
        return self.simulate(state.snapshot, action)

    def simulate(self, snapshot: Snapshot, action: Push, seed: int | None = None, expand: bool = False) -> Step:
        """``action`` from ``snapshot``; with a ``seed`` and ``expand``, the new state carries its candidates
        (shuffled by ``seed``) and, with a ``prior``, their priors: a planning worker's job
        (``more.planning.pool``)."""
        world = self.world
        world.restore(snapshot)
        out = world.push(*action.to_world(world.workspace))
        self.simulated += 1
        if out.fault:
            return Step(state=None, valid=False, fault=out.fault)
        after = world.snapshot()
        if same_scene(after.positions(), snapshot.positions()):
            return Step(state=None, valid=False, fault="no_change")
        if self.repeats(after):
            return Step(state=None, valid=False, fault="repeats_state")
        obs = world.observe()
        self.saw(obs)
        step = self._step(after, obs)
        if seed is None or not expand or step.graspable:
            return step
        pushes = tuple(sample_pushes(obs, np.random.default_rng(seed), self.sampler))
        priors = None
        if self.prior is not None and pushes:
            priors = tuple(float(v) for v in self.prior.score(obs, pushes))
        return Step(SimState(step.state.snapshot, obs, pushes), obs, step.reward, step.graspable, priors=priors)

    def repeats(self, snapshot: Snapshot) -> bool:
        """Whether ``snapshot`` is a state the episode was in before (``memory``)."""
        return self.memory is not None and self.memory.repeats(snapshot.positions())

    def saw(self, obs: Observation) -> None:
        """Tell the observer about a simulated state (the ``simulated``-th transition)."""
        if self.observer is not None:
            self.observer(obs, self.simulated)

    def _step(self, snapshot: Snapshot, obs: Observation) -> Step:
        q = self.grasp.evaluate(obs).score
        return Step(SimState(snapshot, obs), obs, reward(q, self.terminal_threshold), q > self.terminal_threshold)
