"""The tree search's driver: iterations, caches, backpropagation, early stop, serial and parallel.

What differs between MCTS and MORE is a rule set (``more.search.rules``, the ``Rules`` value that
``SearchConfig.rules`` holds); this module only applies it. Per iteration: select down the tree and expand
one action, roll out from the new node, back the rollout's value up with discount gamma. A state's
reward is r = 0.2 clip(q, 0, 1) + 1[q > 1]; a rollout's value is the max over its states of
gamma^k r_k.

Deviation from the reference, kept small on purpose: a selection that ends on a terminal node
without expanding anything (every branch below is exhausted) still counts as an iteration and backs
up that node's own reward, so the loop always terminates within ``budget``.

Parallel search (``AsyncTransitionModel`` with ``concurrency`` k > 1): the same tree and rules with
up to k iterations in flight. Each iteration is a generator that yields the transitions it needs;
the driver submits each one as soon as it is asked for and resumes the iterations strictly in the
order of their requests (a FIFO): the oldest waits for its answer, is resumed, and its next request
goes out while the others' are still simulating. Answers that arrive early wait their turn, so the
tree depends on k and the seed, never on which worker answers first. An in-flight iteration counts on
its path as a visit that returned 0 (virtual loss: the lowest reward), so the next selections prefer
other branches; untried actions are claimed when an iteration starts expanding them. When the search
stops early, every transition still in flight is cancelled: rollouts back up what they reached,
expansions give their action back to ``untried``. With k = 1 this is exactly the serial search:
every request is answered before anything else runs.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Generator, Hashable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from more.search.config import SearchConfig
from more.search.rules import ChildView, PriorOf, Rules
from more.search.types import (
    Node,
    Prior,
    SearchResult,
    SearchStats,
    Step,
    Transition,
    TransitionModel,
    UniformPrior,
)


class _Truncate(Exception):
    """Thrown into an in-flight iteration when the search stops before its transition was simulated."""


_WAIT = None
"""What an iteration yields when everything it could select is being expanded by others."""


@dataclass(frozen=True)
class _Request:
    key: tuple[str, Hashable]
    transition: Transition


_Iteration = Generator[_Request | None, None, Any]


@dataclass
class _Run:
    """Mutable bookkeeping of one search: caches (made anew for every search, as the reference clears
    them after every real action) and counters. States are keyed by path uids ("r", "r.3", "r.3.0")
    built from each action's index in its state's candidate list."""

    model: TransitionModel
    prior: Prior
    config: SearchConfig
    rules: Rules
    rng: np.random.Generator
    actions: dict[str, list[Hashable]] = field(default_factory=dict)  # pruned as actions prove invalid
    originals: dict[str, list[Hashable]] = field(default_factory=dict)  # as sampled, for uids
    priors: dict[str, dict[Hashable, float]] = field(default_factory=dict)
    steps: dict[tuple[str, Hashable], Step] = field(default_factory=dict)
    simulations: int = 0
    invalid: int = 0

    def state_actions(self, uid: str, step: Step) -> list[Hashable]:
        """The candidate actions of a state (sampled once, then pruned in place)."""
        if uid not in self.actions:
            acts = list(self.model.actions(step.state))
            self.actions[uid], self.originals[uid] = acts, list(acts)
            if self.rules.uses_prior and acts:
                raw = step.priors if step.priors is not None else self.prior.score(step.observation, acts)
                values = np.clip(np.asarray(raw, float), 0.0, self.config.prior_max)
                self.priors[uid] = dict(zip(acts, values.tolist(), strict=True))
        return self.actions[uid]

    def prior_of(self, uid: str, action: Hashable) -> float:
        return self.priors.get(uid, {}).get(action, 0.0)

    def priors_at(self, uid: str) -> PriorOf:
        """The prior of each action of state ``uid``, as the rules take it."""
        values = self.priors.get(uid, {})
        return lambda action: values.get(action, 0.0)

    def child_uid(self, uid: str, action: Hashable) -> str:
        return f"{uid}.{self.originals[uid].index(action)}"

    def simulate(self, uid: str, step: Step, action: Hashable, expand: bool) -> Generator[_Request, None, Step | None]:
        """The (cached) transition, asked of the driver when new; None, with the action pruned from
        the state, when invalid."""
        key = (uid, action)
        if key not in self.steps:
            yield _Request(key, Transition(step.state, action, expand))
        out = self.steps[key]
        if out.valid:
            return out
        acts = self.actions.get(uid)
        if acts is not None and action in acts:
            acts.remove(action)
        return None

    def record(self, key: tuple[str, Hashable], out: Step) -> None:
        self.simulations += 1
        self.invalid += not out.valid
        self.steps[key] = out


def search(model: TransitionModel, root: Step, config: SearchConfig, rng: np.random.Generator,
           prior: Prior | None = None) -> SearchResult:
    """Search from ``root`` and return the root action to execute (see the module docstring); a
    model with ``concurrency`` > 1 and ``submit``/``collect`` (``AsyncTransitionModel``) is searched in parallel."""
    run = _Run(model, prior or UniformPrior(), config, config.rules, rng)
    tree = Node(step=root, depth=0, uid="r")
    tree.untried = _ordered(run, tree, run.state_actions("r", root))
    width = max(1, int(getattr(model, "concurrency", 1)))
    driver = _Driver(run, tree)
    flying: deque[_Slot] = deque()  # in the order of their requests
    tickets: dict[tuple[str, Hashable], Hashable] = {}

    def send(slot: _Slot) -> None:
        req = slot.request
        if req is not None and req.key not in run.steps and req.key not in tickets:
            tickets[req.key] = _submit(model, req.transition)
        flying.append(slot)

    started, limit = 0, config.budget
    while True:
        while not driver.stopped and started < limit and len(flying) < width:
            started += 1
            slot = _Slot(_iteration(run, tree))
            if not driver.advance(slot):
                send(slot)
        if not flying:
            wider = _widened(config, tree, limit)
            if driver.stopped or wider == limit:
                break
            limit = wider
            continue
        if driver.stopped:
            for ticket in tickets.values():
                _cancel(model, ticket)
            driver.truncate(list(flying))
            break
        slot = flying.popleft()
        if slot.request is not None and slot.request.key not in run.steps:
            run.record(slot.request.key, _collect(model, tickets.pop(slot.request.key)))
        if not driver.advance(slot):
            send(slot)
    action, value = _final_choice(run, tree)
    path: list[Hashable] = []
    node = tree
    while node.children:
        node = max(node.children.values(), key=lambda n: n.best_return)
        path.append(node.action)
    nodes = list(tree.iter_nodes())
    stats = SearchStats(iterations=driver.completed, simulations=run.simulations, invalid=run.invalid,
                        nodes=len(nodes), early_stopped=driver.early, max_depth_reached=max(n.depth for n in nodes))
    return SearchResult(action, value, tree, stats, tuple(path))


def _widened(config: SearchConfig, tree: Node, limit: int) -> int:
    """The iteration limit after ``limit`` iterations ended: ``budget`` more while no root child's
    best return reaches ``widen_below``, up to ``max_budget`` (``SearchConfig``); else ``limit``."""
    if config.widen_below <= 0 or limit >= config.max_budget:
        return limit
    best = max((c.best_return for c in tree.children.values()), default=0.0)
    return limit if best >= config.widen_below else min(config.max_budget, limit + config.budget)


def _submit(model: TransitionModel, transition: Transition) -> Hashable:
    submit = getattr(model, "submit", None)
    return transition if submit is None else submit(transition)


def _collect(model: TransitionModel, ticket: Hashable) -> Step:
    collect = getattr(model, "collect", None)
    return model.step(ticket.state, ticket.action) if collect is None else collect(ticket)  # type: ignore[attr-defined]


def _cancel(model: TransitionModel, ticket: Hashable) -> None:
    cancel = getattr(model, "cancel", None)
    if cancel is not None:
        cancel(ticket)


@dataclass
class _Slot:
    """One iteration in flight: its generator and the transition it waits for (None: it waits for
    the expansions ahead of it)."""

    gen: _Iteration
    request: _Request | None = None


@dataclass
class _Driver:
    """Resumes iterations, backs up the finished ones and applies the early-stop rule."""

    run: _Run
    tree: Node
    completed: int = 0
    flag: bool = False
    early: bool = False
    stopped: bool = False

    def advance(self, slot: _Slot, throw: BaseException | None = None) -> bool:
        """Run ``slot`` to its next request; True when its iteration ended (and was backed up)."""
        try:
            slot.request = slot.gen.throw(throw) if throw is not None else slot.gen.send(None)
            return False
        except StopIteration as end:
            if end.value is not None:
                self._finish(*end.value)
            return True

    def _finish(self, leaf: Node, value: float) -> None:
        cfg = self.run.config
        _backpropagate(leaf, value, cfg.discount)
        self.completed += 1
        if cfg.early_stop and not self.stopped:
            # "fully expanded": every root action simulated, not merely claimed by an iteration in flight
            stop_level = 2 if not self.tree.untried and not self.tree.pending else 1
            hit = leaf.depth == stop_level and leaf.step.graspable and leaf is not self.tree
            self.flag = self.flag or hit
            if self.flag and self.completed - 1 > cfg.early_after:
                self.early = self.stopped = True

    def truncate(self, flying: list[_Slot]) -> None:
        """End every in-flight iteration: hand it what is answered already (a transition it shares
        with an iteration ahead of it), then stop it."""
        for slot in flying:
            ended = False
            while not ended and slot.request is not None and slot.request.key in self.run.steps:
                ended = self.advance(slot)
            if not ended and not self.advance(slot, _Truncate()):
                raise RuntimeError("an iteration kept running after the search stopped")


def _iteration(run: _Run, tree: Node) -> _Iteration:
    """One iteration: select and expand, then roll out; returns (leaf, value), or None when the
    search stopped before it expanded anything."""
    try:
        leaf = yield from _select_and_expand(run, tree)
    except _Truncate:
        return None
    _mark(leaf, +1)
    try:
        value = yield from _rollout(run, leaf)
    finally:
        _mark(leaf, -1)
    return leaf, value


def _mark(node: Node | None, delta: int) -> None:
    while node is not None:
        node.inflight += delta
        node = node.parent


def _ordered(run: _Run, node: Node, actions: list[Hashable]) -> list[Hashable]:
    """Untried actions in pop order (the search pops from the end), by the rules' ``order``."""
    return run.rules.order(actions, run.priors_at(node.uid))


def _terminal(run: _Run, node: Node) -> bool:
    if node.depth >= run.config.max_depth or node.step.graspable:
        return True
    if not run.state_actions(node.uid, node.step):
        return True
    return not node.untried and not node.children and not node.pending


def _expand(run: _Run, node: Node, action: Hashable) -> Generator[_Request, None, Node | None]:
    _mark(node, +1)
    node.pending += 1
    try:
        out = yield from run.simulate(node.uid, node.step, action, node.depth + 1 < run.config.max_depth)
    except _Truncate:
        node.untried.append(action)  # never simulated: it competes on its prior in the final choice
        raise
    finally:
        node.pending -= 1
        _mark(node, -1)
    if out is None:
        node.pruned[action] = run.steps[(node.uid, action)].fault
        return None
    child = Node(step=out, depth=node.depth + 1, action=action, parent=node,
                 prior=run.prior_of(node.uid, action), uid=run.child_uid(node.uid, action))
    if child.depth < run.config.max_depth and not out.graspable:  # a terminal state is never expanded:
        child.untried = _ordered(run, child, run.state_actions(child.uid, out))  # spare its sampling and prior
    node.children[action] = child
    return child


def _score(run: _Run, child: Node, parent: Node) -> float:
    """The rules' selection score; iterations in flight count as visits that returned 0 (virtual loss)."""
    returns = child.returns + [0.0] * child.inflight if child.inflight else child.returns
    view = ChildView(returns, child.visits + child.inflight, child.prior, parent.visits + parent.inflight)
    return run.rules.score(view)


class _BestChild:
    """The highest-scoring child of a node (the first of equals), found once and only when asked."""

    def __init__(self, run: _Run, node: Node) -> None:
        self.run, self.node, self._best = run, node, None
        self._found = False

    def child(self) -> Node | None:
        if not self._found:
            self._found = True
            children = self.node.children.values()
            self._best = max(children, key=lambda n: _score(self.run, n, self.node), default=None)
        return self._best

    def score(self) -> float | None:
        best = self.child()
        return None if best is None else _score(self.run, best, self.node)


def _select_and_expand(run: _Run, tree: Node) -> Generator[_Request | None, None, Node]:
    node = tree
    while not _terminal(run, node):
        best = _BestChild(run, node)
        if node.untried and run.rules.expands_first(run.prior_of(node.uid, node.untried[-1]), best.score):
            child = yield from _expand(run, node, node.untried.pop())
            if child is not None:
                return child
            continue
        if best.child() is None:  # only expansions in flight here: look again once they are simulated
            yield _WAIT
            node = tree
            continue
        node = best.child()
    return node


def _rollout(run: _Run, leaf: Node) -> Generator[_Request, None, float]:
    """Max over the rollout's states of gamma^k r_k, the leaf's own reward at k = 0 (over the states
    reached so far when the search stops first)."""
    cfg = run.config
    values = [leaf.step.reward]
    uid, step, depth, k = leaf.uid, leaf.step, leaf.depth, 0
    try:
        while depth < cfg.max_depth and not step.graspable:
            acts = run.state_actions(uid, step)
            nxt = None
            while acts and nxt is None:
                action = run.rules.rollout(acts, run.priors_at(uid), run.rng)
                nxt = yield from run.simulate(uid, step, action, depth + 1 < cfg.max_depth)
            if nxt is None:
                break
            k += 1
            depth += 1
            uid, step = run.child_uid(uid, action), nxt
            values.append(step.reward * cfg.discount ** k)
    except _Truncate:
        pass
    return max(values)


def _backpropagate(leaf: Node, value: float, discount: float) -> None:
    node: Node | None = leaf
    while node is not None:
        node.visits += 1
        node.returns.append(value)
        value *= discount
        node = node.parent


def _final_choice(run: _Run, tree: Node) -> tuple[Hashable | None, float]:
    """The root action the rules' ``final`` scores highest (the first of equals), and its score."""
    scores = run.rules.final(tree, run.priors_at(tree.uid))
    if not scores:
        return None, 0.0
    action = max(scores, key=scores.__getitem__)
    return action, float(scores[action])
