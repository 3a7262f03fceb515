"""The search's rules as values, composed the way mctx composes its policies: a ``Rules`` is five
small functions with their parameters bound, and ``mcts(c, top_m)`` and ``more(top_m)`` make the two
sets of them, side by side below. The driver (``more.search.driver``) applies the ``Rules`` value
that ``SearchConfig.rules`` holds and knows neither: a new rule set is a new ``Rules`` value (a
config names its factory with ``_target_``), with no change to the driver.

    rule              MCTS (docs/REFERENCE.md §8)                 MORE (docs/REFERENCE.md §9)
    uses_prior        no                                        the PPN scores each new state's actions
    score             UCB: mean of the best m returns           Q_guide = (prior + best m returns, a
                      + C sqrt(ln N_parent / N)                 placeholder 0 included) / (1 + N)
    expands_first     every untried action, before selecting    the next untried action when its prior
                                                                >= the best child's Q_guide
    order             the model's candidate order               the prior's ranking (best expanded first)
    rollout           uniform over the state's actions          greedy on the prior
    final             the best single return                    Q_best = prior + max return (placeholder 0),
                                                                over simulated actions only

The search pops untried actions from the end of a list, so ``order`` returns the pop order: the
first action to expand comes last.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass, fields
from functools import partial

import numpy as np

from more.search.types import Node

PriorOf = Callable[[Hashable], float]
"""The clipped prior of an action in the state at hand (0 when the rules use none)."""


@dataclass(frozen=True, slots=True)
class ChildView:
    """What a selection score sees of one child.

    Attributes:
        returns: its backed-up returns, each iteration in flight through it counted as a return of 0
            (virtual loss, parallel search only).
        visits: N, iterations in flight included.
        prior: the clipped prior of the action into it (0 without a prior).
        parent_visits: the parent's N, iterations in flight included.
    """

    returns: Sequence[float]
    visits: int
    prior: float
    parent_visits: int


@dataclass(frozen=True)
class Rules:
    """One rule set of the tree search.

    Attributes:
        name: the rule set's name (``mcts``, ``more``), for messages and recordings.
        uses_prior: the prior scores every expanded state's actions (``Prior.score``); without it
            every prior is 0.
        score: ``(child) -> float``, the selection score, its parameters bound (``functools.partial``);
            the highest child is descended into.
        expands_first: ``(prior of the next untried action, best child's score) -> bool``: expand that
            action rather than descend. The score is a thunk (computed only if the rule asks) that
            gives None when the node has no child yet.
        order: ``(actions, prior) -> actions`` in pop order (the first to expand last).
        rollout: ``(actions, prior, rng) -> action``, the rollout policy at one state.
        final: ``(root, prior) -> {action: value}``: the root actions competing for execution; the
            search executes the highest (the first of equals).
    """

    name: str
    uses_prior: bool
    score: Callable[[ChildView], float]
    expands_first: Callable[[float, Callable[[], float | None]], bool]
    order: Callable[[Sequence[Hashable], PriorOf], list[Hashable]]
    rollout: Callable[[Sequence[Hashable], PriorOf, np.random.Generator], Hashable]
    final: Callable[[Node, PriorOf], dict[Hashable, float]]

    def __repr__(self) -> str:
        # stable across processes (a run's stamp may hold it): functions by name, bound parameters by value
        parts = [f"{f.name}={_describe(getattr(self, f.name))}" for f in fields(self)]
        return f"Rules({', '.join(parts)})"


def _describe(value: object) -> str:
    if isinstance(value, partial):
        bound = ", ".join(f"{k}={v!r}" for k, v in value.keywords.items())
        return f"{_describe(value.func)}({bound})"
    return getattr(value, "__qualname__", None) or repr(value)


# --- MCTS (docs/REFERENCE.md §8) -------------------------------------------------------------------

def ucb(child: ChildView, c: float, top_m: int) -> float:
    """Mean of the best ``top_m`` returns (over at most ``top_m`` visits) + c sqrt(ln N_parent / N)."""
    best = sorted(child.returns, reverse=True)[:top_m]
    q = sum(best) / max(1, min(child.visits, top_m))
    return q + c * math.sqrt(math.log(max(child.parent_visits, 1)) / max(child.visits, 1))


def always(next_prior: float, best_score: Callable[[], float | None]) -> bool:
    """Expand every untried action before selecting among the children."""
    return True


def as_sampled(actions: Sequence[Hashable], prior: PriorOf) -> list[Hashable]:
    """The model's candidate order."""
    return list(actions)


def uniform_rollout(actions: Sequence[Hashable], prior: PriorOf, rng: np.random.Generator) -> Hashable:
    """A uniformly random action."""
    return actions[int(rng.integers(len(actions)))]


def best_return(root: Node, prior: PriorOf) -> dict[Hashable, float]:
    """Each expanded root action's best single return (m = 1, C = 0)."""
    return {a: c.best_return for a, c in root.children.items()}


# --- MORE (docs/REFERENCE.md §9) -------------------------------------------------------------------

def q_guide(child: ChildView, top_m: int) -> float:
    """(prior + the best ``top_m`` returns, a placeholder 0 among them) / (1 + N): no exploration term
    (the paper's C = 0)."""
    best = sorted([0.0, *child.returns], reverse=True)[:top_m]
    return (child.prior + sum(best)) / (1 + child.visits)


def prior_beats_best_child(next_prior: float, best_score: Callable[[], float | None]) -> bool:
    """An unexpanded action scores its prior: expand it unless a child's Q_guide is higher."""
    best = best_score()
    return best is None or next_prior >= best


def by_prior(actions: Sequence[Hashable], prior: PriorOf) -> list[Hashable]:
    """Ascending prior (stable: ties keep the model's order), so the best is popped first."""
    return sorted(actions, key=prior)


def greedy_rollout(actions: Sequence[Hashable], prior: PriorOf, rng: np.random.Generator) -> Hashable:
    """The action of the highest prior (the first of equals)."""
    return max(actions, key=prior)


def prior_plus_best_return(root: Node, prior: PriorOf) -> dict[Hashable, float]:
    """Q_best = prior + max(0, best return) over the expanded (simulated) actions only. The
    reference also lets unexpanded actions compete on their prior alone; that executes pushes
    nobody simulated (one that starts in collision, sends the target off the table, or repeats a
    state), and in parallel search a truncated expansion would be one of them."""
    return {a: c.prior + max(0.0, c.best_return) for a, c in root.children.items()}


def _positive(top_m: int) -> int:
    if int(top_m) < 1:
        raise ValueError(f"top_m must be >= 1, got {top_m}")
    return int(top_m)


def mcts(c: float = 2.0, top_m: int = 10) -> Rules:
    """MCTS as the reference plays it: UCB with exploration ``c`` over the best ``top_m`` returns."""
    return Rules("mcts", uses_prior=False, score=partial(ucb, c=float(c), top_m=_positive(top_m)),
                 expands_first=always, order=as_sampled, rollout=uniform_rollout, final=best_return)


def more(top_m: int = 3) -> Rules:
    """MORE: Q_guide over the prior and the best ``top_m`` returns, prior-ordered expansion, greedy
    rollouts, Q_best as the final choice."""
    return Rules("more", uses_prior=True, score=partial(q_guide, top_m=_positive(top_m)),
                 expands_first=prior_beats_best_child, order=by_prior, rollout=greedy_rollout,
                 final=prior_plus_best_return)


MCTS = mcts()
"""The reference's MCTS (c 2, top_m 10), ``SearchConfig``'s default."""
MORE = more()
"""The reference's MORE (top_m 3)."""
