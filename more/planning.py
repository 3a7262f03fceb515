"""The planning world as the search's transition model (``more.search.TransitionModel``).

A state is a ``SimState`` (world snapshot + its observation); ``step`` restores the snapshot, runs
the push, settles and scores the result with the grasp evaluator. A push is invalid when the
simulator refuses it (start in collision, blow-up) or when *any* block's centre leaves the
workspace, as the reference's ``simulate`` rejects it (reference-facts §5).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from more.actions import Push, SamplerConfig, sample_pushes
from more.grasp.base import GraspEvaluator
from more.record import NullRecorder, Recorder
from more.search.types import Step
from more.sim.observation import Observation
from more.sim.world import Snapshot, World

TERMINAL_THRESHOLD = 1.0
"""Planning counts a state graspable (terminal, +1) only above this grasp score (DESIGN §6)."""


def reward(q: float, terminal_threshold: float = TERMINAL_THRESHOLD) -> float:
    """r = 0.2 * clip(q, 0, 1) + 1[q > threshold] (reference-facts §8)."""
    return 0.2 * float(np.clip(q, 0.0, 1.0)) + float(q > terminal_threshold)


@dataclass(frozen=True)
class SimState:
    """A planning state: the blocks' exact snapshot and the observation of it."""

    snapshot: Snapshot
    observation: Observation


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
    """

    world: World
    grasp: GraspEvaluator
    rng: np.random.Generator
    sampler: SamplerConfig = field(default_factory=SamplerConfig)
    recorder: Recorder | NullRecorder = field(default_factory=NullRecorder)
    terminal_threshold: float = TERMINAL_THRESHOLD
    simulated: int = 0

    def root(self, snapshot: Snapshot) -> Step:
        """The search root for the execution world's ``snapshot``."""
        self.world.restore(snapshot)
        return self._step(snapshot, self.world.observe())

    def actions(self, state: SimState) -> list[Push]:
        return sample_pushes(state.observation, self.rng, self.sampler)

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

    def _step(self, snapshot: Snapshot, obs: Observation) -> Step:
        q = self.grasp.evaluate(obs).score
        return Step(SimState(snapshot, obs), obs, reward(q, self.terminal_threshold), q > self.terminal_threshold)
