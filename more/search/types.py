"""What the tree search sees of the world: a transition model and a prior, as small frozen records.

The search never imports the simulator (mctx's discipline): a state is an opaque handle, an action
any hashable value. ``more.planning.model.PlanningModel`` implements ``TransitionModel`` on a PyBullet world;
``tests/test_search.py`` implements it on a toy chain.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np


@dataclass(frozen=True)
class Step:
    """One state reached by the model (the root, or the result of an action).

    Attributes:
        state: opaque handle the model can ``step`` from again (a world snapshot in planning).
        observation: what a prior scores actions on (``Observation`` in planning); may be None.
        reward: r(s) = 0.2 * clip(q, 0, 1) + 1[q > 1.0], in [0, 1.2] (docs/REFERENCE.md §8).
        graspable: the state is terminal because the target can be grasped (q > 1.0).
        valid: False when the action could not be simulated or left the workspace: the action is
            pruned and every other field is meaningless.
        priors: the prior of each of the state's actions, in ``model.actions(state)``'s order, when
            the model scored them where it simulated the state (a planning worker); None: the search
            asks its ``Prior``.
        fault: why an invalid action is invalid, in the model's words (planning:
            ``more.world.push_rule.FAULTS``, ``no_change``, ``repeats_state``); ``""`` when valid.
    """

    state: Any
    observation: Any = None
    reward: float = 0.0
    graspable: bool = False
    valid: bool = True
    priors: tuple[float, ...] | None = None
    fault: str = ""


class TransitionModel(Protocol):
    """The search's view of the world. Deterministic: the same (state, action) gives the same Step."""

    def actions(self, state: Any) -> Sequence[Hashable]:
        """Candidate actions of ``state``, in the order the search pops them from the end."""
        ...

    def step(self, state: Any, action: Hashable) -> Step:
        """Simulate ``action`` from ``state``."""
        ...


@dataclass(frozen=True)
class Transition:
    """One transition the search asks of a model.

    Attributes:
        state: the handle to step from (a ``Step.state``).
        action: the action to simulate from it.
        expand: the search may ask for the resulting state's candidate actions (it lies above the
            depth limit); a model that samples candidates where it simulates can skip them when False.
    """

    state: Any
    action: Hashable
    expand: bool = True


class AsyncTransitionModel(TransitionModel, Protocol):
    """A transition model that simulates up to ``concurrency`` transitions at once (worker processes
    in planning). The search then keeps that many iterations in flight (``more.search.driver``)."""

    concurrency: int

    def submit(self, transition: Transition) -> Hashable:
        """Start simulating ``transition``; returns a ticket for ``collect``."""
        ...

    def collect(self, ticket: Hashable) -> Step:
        """The submitted transition's Step (what ``step(t.state, t.action)`` gives), waiting for it."""
        ...

    def cancel(self, ticket: Hashable) -> None:
        """The search no longer wants this transition (it stopped): drop its answer."""
        ...


class Prior(Protocol):
    """Scores candidate actions of a state (the PPN in MORE)."""

    def score(self, observation: Any, actions: Sequence[Hashable]) -> np.ndarray:
        """``[len(actions)]`` values in the return's units (clipped to [0, eta] by the search)."""
        ...


class UniformPrior:
    """Every action scores 0: plain MCTS."""

    def score(self, observation: Any, actions: Sequence[Hashable]) -> np.ndarray:
        return np.zeros(len(actions))


@dataclass
class Node:
    """A tree node: the state reached by ``action`` from ``parent``.

    Attributes:
        step: the model's Step for this state (``step.state`` is the handle).
        depth: pushes from the root (root 0).
        action: the action that led here (None at the root).
        parent: the parent node (None at the root).
        visits: N, backpropagated visits.
        returns: every backpropagated return, discounted to this node.
        children: action -> child, in expansion order.
        untried: actions not expanded yet; the search pops the last one.
        prior: the prior of ``action`` in the parent's state (0 for a uniform prior).
        uid: a path id ("r", "r.3.0", ...) for caches and recordings.
        inflight: iterations in flight through this node (parallel search); each counts as a visit
            that returned 0 (virtual loss) until its real return is backed up.
        pending: expansions of this node's actions in flight (parallel search).
        pruned: actions of this node the model found invalid when expanding them, with the model's
            ``Step.fault`` (data collection stores the rejected ones as labelled bad actions).
    """

    step: Step
    depth: int
    action: Hashable | None = None
    parent: Node | None = None
    visits: int = 0
    returns: list[float] = field(default_factory=list)
    children: dict[Hashable, Node] = field(default_factory=dict)
    untried: list[Hashable] = field(default_factory=list)
    prior: float = 0.0
    uid: str = "r"
    inflight: int = 0
    pending: int = 0
    pruned: dict[Hashable, str] = field(default_factory=dict)

    @property
    def best_return(self) -> float:
        return max(self.returns, default=0.0)

    def iter_nodes(self):
        """This node and every descendant, breadth first."""
        queue = [self]
        while queue:
            node = queue.pop(0)
            yield node
            queue.extend(node.children.values())


@dataclass(frozen=True)
class SearchStats:
    """What a search spent.

    Attributes:
        iterations: iterations run (<= budget).
        simulations: ``model.step`` calls made (expansions, rollout steps; pruned ones included).
        invalid: of those, steps that came back invalid (pruned).
        nodes: tree nodes at the end, root included.
        early_stopped: the search ended on the early-stop rule.
        max_depth_reached: deepest tree node.
    """

    iterations: int
    simulations: int
    invalid: int
    nodes: int
    early_stopped: bool
    max_depth_reached: int


@dataclass(frozen=True)
class SearchResult:
    """The search's answer.

    Attributes:
        action: the root action to execute (None when the root has no valid child).
        value: its score under the rule set's final choice.
        root: the tree, for recordings and training data.
        stats: costs.
        path: actions of the best branch from the root, following the best return.
    """

    action: Hashable | None
    value: float
    root: Node
    stats: SearchStats
    path: tuple[Hashable, ...] = ()
