"""The tree search: plain MCTS (reference-facts §8) and, with ``use_prior``, MORE's guided rules (§9).

One implementation, two configurations. Per iteration: select down the tree and expand one action,
roll out from the new node, back the rollout's value up with discount gamma. A state's reward is
r = 0.2 clip(q, 0, 1) + 1[q > 1]; a rollout's value is the max over its states of gamma^k r_k.

Deviation from the reference, kept small on purpose: a selection that ends on a terminal node
without expanding anything (every branch below is exhausted) still counts as an iteration and backs
up that node's own reward, so the loop always terminates within ``budget``.
"""

from __future__ import annotations

import math
from collections.abc import Hashable
from dataclasses import dataclass, field

import numpy as np

from more.search.types import Node, Prior, SearchConfig, SearchResult, SearchStats, Step, TransitionModel, UniformPrior


@dataclass
class _Run:
    """Mutable bookkeeping of one search: caches (made anew for every search, as the reference clears
    them after every real action) and counters. States are keyed by path uids ("r", "r.3", "r.3.0")
    built from each action's index in its state's candidate list."""

    model: TransitionModel
    prior: Prior
    config: SearchConfig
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
            if self.config.use_prior and acts:
                values = np.clip(np.asarray(self.prior.score(step.observation, acts), float), 0.0,
                                 self.config.prior_max)
                self.priors[uid] = dict(zip(acts, values.tolist(), strict=True))
        return self.actions[uid]

    def prior_of(self, uid: str, action: Hashable) -> float:
        return self.priors.get(uid, {}).get(action, 0.0)

    def child_uid(self, uid: str, action: Hashable) -> str:
        return f"{uid}.{self.originals[uid].index(action)}"

    def simulate(self, uid: str, step: Step, action: Hashable) -> Step | None:
        """The (cached) transition; None, with the action pruned from the state, when invalid."""
        key = (uid, action)
        if key not in self.steps:
            self.simulations += 1
            self.steps[key] = out = self.model.step(step.state, action)
            self.invalid += not out.valid
        out = self.steps[key]
        if out.valid:
            return out
        acts = self.actions.get(uid)
        if acts is not None and action in acts:
            acts.remove(action)
        return None


def search(model: TransitionModel, root: Step, config: SearchConfig, rng: np.random.Generator,
           prior: Prior | None = None) -> SearchResult:
    """Search from ``root`` and return the root action to execute (see the module docstring)."""
    run = _Run(model, prior or UniformPrior(), config, rng)
    tree = Node(step=root, depth=0, uid="r")
    tree.untried = _ordered(run, tree, run.state_actions("r", root))
    flag = False
    early = False
    it = 0
    for it in range(config.budget):
        leaf = _select_and_expand(run, tree)
        value = _rollout(run, leaf)
        _backpropagate(leaf, value, config.discount)
        if config.early_stop:
            stop_level = 2 if not tree.untried else 1
            hit = leaf.depth == stop_level and leaf.step.graspable and leaf is not tree
            flag = flag or hit
            if flag and it > config.early_after:
                early = True
                break
    action, value = _final_choice(run, tree)
    path: list[Hashable] = []
    node = tree
    while node.children:
        node = max(node.children.values(), key=lambda n: n.best_return)
        path.append(node.action)
    nodes = list(tree.iter_nodes())
    stats = SearchStats(iterations=it + 1, simulations=run.simulations, invalid=run.invalid, nodes=len(nodes),
                        early_stopped=early, max_depth_reached=max(n.depth for n in nodes))
    return SearchResult(action, value, tree, stats, tuple(path))


def _ordered(run: _Run, node: Node, actions: list[Hashable]) -> list[Hashable]:
    """Untried actions in pop order (the search pops from the end): the model's order for MCTS, the
    prior's ranking (best last) with ``use_prior``."""
    acts = list(actions)
    if run.config.use_prior:
        acts.sort(key=lambda a: run.prior_of(node.uid, a))  # stable: ties keep the model's order
    return acts


def _terminal(run: _Run, node: Node) -> bool:
    if node.depth >= run.config.max_depth or node.step.graspable:
        return True
    if not run.state_actions(node.uid, node.step):
        return True
    return not node.untried and not node.children


def _expand(run: _Run, node: Node, action: Hashable) -> Node | None:
    out = run.simulate(node.uid, node.step, action)
    if out is None:
        return None
    child = Node(step=out, depth=node.depth + 1, action=action, parent=node,
                 prior=run.prior_of(node.uid, action), uid=run.child_uid(node.uid, action))
    if child.depth < run.config.max_depth and not out.graspable:  # a terminal state is never expanded:
        child.untried = _ordered(run, child, run.state_actions(child.uid, out))  # spare its sampling and prior
    node.children[action] = child
    return child


def _q_search(run: _Run, child: Node, parent_visits: int) -> float:
    cfg = run.config
    if cfg.use_prior:
        # Q_guide = (prior + sum of the best m returns, a placeholder 0 included) / N, N from 1 (§9)
        best = sorted([0.0, *child.returns], reverse=True)[: cfg.top_m]
        return (child.prior + sum(best)) / (1 + child.visits)
    best = sorted(child.returns, reverse=True)[: cfg.top_m]
    q = sum(best) / max(1, min(child.visits, cfg.top_m))
    return q + cfg.c * math.sqrt(math.log(max(parent_visits, 1)) / max(child.visits, 1))


def _select_and_expand(run: _Run, tree: Node) -> Node:
    node = tree
    while not _terminal(run, node):
        if run.config.use_prior:
            # An unexpanded action scores its clipped prior, so expansion follows the prior's ranking.
            best_child = max(node.children.values(), key=lambda n: _q_search(run, n, node.visits), default=None)
            best_new = node.untried[-1] if node.untried else None
            if best_new is not None and (best_child is None or
                                         run.prior_of(node.uid, best_new) >= _q_search(run, best_child, node.visits)):
                node.untried.pop()
                child = _expand(run, node, best_new)
                if child is not None:
                    return child
                continue
            node = best_child
            continue
        if node.untried:
            child = _expand(run, node, node.untried.pop())
            if child is not None:
                return child
            continue
        node = max(node.children.values(), key=lambda n: _q_search(run, n, node.visits))
    return node


def _rollout(run: _Run, leaf: Node) -> float:
    """Max over the rollout's states of gamma^k r_k, the leaf's own reward at k = 0."""
    cfg = run.config
    values = [leaf.step.reward]
    uid, step, depth, k = leaf.uid, leaf.step, leaf.depth, 0
    while depth < cfg.max_depth and not step.graspable:
        acts = run.state_actions(uid, step)
        nxt = None
        while acts and nxt is None:
            if cfg.rollout == "greedy":
                action = max(acts, key=lambda a: run.prior_of(uid, a))
            else:
                action = acts[int(run.rng.integers(len(acts)))]
            nxt = run.simulate(uid, step, action)
        if nxt is None:
            break
        k += 1
        depth += 1
        uid, step = run.child_uid(uid, action), nxt
        values.append(step.reward * cfg.discount ** k)
    return max(values)


def _backpropagate(leaf: Node, value: float, discount: float) -> None:
    node: Node | None = leaf
    while node is not None:
        node.visits += 1
        node.returns.append(value)
        value *= discount
        node = node.parent


def _final_choice(run: _Run, tree: Node) -> tuple[Hashable | None, float]:
    """MCTS: the child with the best single return (m = 1, C = 0). MORE: Q_best = max return
    (placeholder 0 included) + prior, unexpanded actions competing on their prior alone."""
    if run.config.use_prior:
        scores = {a: c.prior + max(0.0, c.best_return) for a, c in tree.children.items()}
        for a in tree.untried:
            scores.setdefault(a, run.prior_of(tree.uid, a))
    else:
        scores = {a: c.best_return for a, c in tree.children.items()}
    if not scores:
        return None, 0.0
    action = max(scores, key=scores.__getitem__)
    return action, float(scores[action])
