"""The parallel search core (``concurrency`` > 1) on toy models: the same tree and rules as the
serial search, k iterations in flight, virtual loss, early stop that leaves a consistent tree."""

from __future__ import annotations

import numpy as np
import pytest
from test_more import MORE, PRIOR
from test_more import model as guided_model
from test_search import GRASPABLE, ConstantPrior, TreeModel, golden_model

from more.search import SearchConfig, search


class BatchedTreeModel(TreeModel):
    """A ``TreeModel`` simulating ``concurrency`` transitions at once (``AsyncTransitionModel``):
    ``submitted`` lists every (state, action) in submission order, ``cancelled`` the ones dropped;
    ``batches`` groups submissions between moments with nothing in flight, ``peak`` is the most in
    flight at once."""

    def __init__(self, *args, concurrency: int = 2, **kw) -> None:
        super().__init__(*args, **kw)
        self.concurrency = concurrency
        self.flying: dict[int, tuple[str, str]] = {}
        self.submitted: list[tuple[str, str]] = []
        self.cancelled: list[tuple[str, str]] = []
        self.batches: list[list[tuple[str, str]]] = []
        self.peak = 0

    def submit(self, t):
        assert len(self.flying) < self.concurrency, "never more transitions in flight than workers"
        if not self.flying:
            self.batches.append([])
        self.batches[-1].append((t.state, t.action))
        self.flying[len(self.submitted)] = (t.state, t.action)
        self.submitted.append((t.state, t.action))
        self.peak = max(self.peak, len(self.flying))
        return len(self.submitted) - 1

    def collect(self, ticket):
        return self.step(*self.flying.pop(ticket))

    def cancel(self, ticket):
        self.cancelled.append(self.flying.pop(ticket))


def batched(m: TreeModel, concurrency: int) -> BatchedTreeModel:
    return BatchedTreeModel(m.edges, m.rewards, m.invalid, concurrency=concurrency)


def signature(res) -> list[tuple]:
    return [(n.uid, n.visits, tuple(round(v, 12) for v in n.returns)) for n in res.root.iter_nodes()]


def assert_consistent(res) -> None:
    """Every node's visits are its returns; nothing left in flight; the root saw every iteration."""
    for n in res.root.iter_nodes():
        assert n.visits == len(n.returns) and n.inflight == 0 and n.pending == 0
    assert res.root.visits == res.stats.iterations


def random_tree() -> TreeModel:
    edges = {"s": [(str(k), f"n{k}") for k in range(5)]}
    for k in range(5):
        edges[f"n{k}"] = [(str(j), f"n{k}{j}") for j in range(4)]
        for j in range(4):
            edges[f"n{k}{j}"] = [(str(i), f"n{k}{j}{i}") for i in range(3)]
    rewards = {s: 0.05 * ((sum(map(ord, s)) * 7) % 5) for s in edges}
    rewards["n213"] = rewards["n3"] = 0.1
    return TreeModel(edges, rewards)


@pytest.mark.parametrize("cfg", [dict(budget=7, early_stop=False), dict(budget=30, early_stop=False),
                                 dict(budget=50), dict(budget=6, **MORE)])
def test_one_worker_through_submit_and_collect_is_the_serial_search(cfg):
    for make in (golden_model, random_tree, guided_model):
        serial, one = make(), batched(make(), 1)
        prior = PRIOR if cfg.get("rules") == "more" else None
        a = search(serial, serial.start(), SearchConfig(**cfg), np.random.default_rng(3), prior)
        b = search(one, one.start(), SearchConfig(**cfg), np.random.default_rng(3), prior)
        assert signature(a) == signature(b) and a.action == b.action and serial.calls == one.calls
        assert all(len(batch) == 1 for batch in one.batches) and not one.cancelled


def test_two_workers_agree_with_the_serial_search_on_the_golden_tree():
    serial, two = golden_model(), batched(golden_model(), 2)
    a = search(serial, serial.start(), SearchConfig(budget=50), np.random.default_rng(0))
    b = search(two, two.start(), SearchConfig(budget=50), np.random.default_rng(0))
    assert a.action == b.action == "a" and a.path == b.path == ("a", "y")
    assert b.stats.early_stopped and b.stats.simulations == a.stats.simulations == 4
    assert two.submitted[:2] == [("s", "b"), ("s", "a")], "both root actions expand at once"
    assert_consistent(b)


def test_two_workers_are_deterministic_and_spend_the_budget():
    runs = []
    for _ in range(2):
        m = batched(random_tree(), 2)
        res = search(m, m.start(), SearchConfig(budget=24, early_stop=False), np.random.default_rng(5))
        assert res.stats.iterations == 24
        assert m.peak == 2 and not m.flying
        assert_consistent(res)
        runs.append((signature(res), m.calls))
    assert runs[0] == runs[1]
    assert len(set(m.calls)) == len(m.calls), "a transition in flight for one iteration is never asked again"


def test_virtual_loss_sends_the_second_iteration_to_another_branch():
    # After both root actions are expanded, A (0.6) beats B (0.5) under UCB. Without virtual loss two
    # iterations in flight would both descend into A; A's in-flight visit (a return of 0) sends the
    # second one into B.
    m = BatchedTreeModel(edges={"s": [("b", "B"), ("a", "A")], "A": [("a1", "A1"), ("a2", "A2")],
                                "B": [("b1", "B1"), ("b2", "B2")]},
                         rewards={"A": 0.6, "B": 0.5}, concurrency=2)
    search(m, m.start(), SearchConfig(budget=4, max_depth=2, early_stop=False), np.random.default_rng(0))
    assert m.submitted[:2] == [("s", "a"), ("s", "b")]
    assert sorted(s for s, _ in m.submitted[2:4]) == ["A", "B"]


def test_guided_search_in_parallel_expands_in_the_priors_order():
    m = batched(guided_model(), 2)
    res = search(m, m.start(), SearchConfig(budget=6, **MORE), np.random.default_rng(0), PRIOR)
    assert m.submitted[:2] == [("s", "a"), ("s", "c")], "the two best priors first"
    assert res.action == "a"
    assert_consistent(res)


def test_early_stop_cancels_what_is_in_flight_and_returns_unexpanded_actions():
    # c (popped first) is graspable at level 1; b's and a's expansions are in flight behind it.
    m = BatchedTreeModel(edges={"s": [("a", "sa"), ("b", "sb"), ("c", "sc")], "sb": [("x", "sbx")]},
                         rewards={"sc": GRASPABLE, "sb": 0.1, "sa": 0.1}, concurrency=3)
    res = search(m, m.start(), SearchConfig(budget=50), np.random.default_rng(0))
    assert res.stats.early_stopped and res.action == "c" and res.stats.iterations == 1
    assert m.submitted == [("s", "c"), ("s", "b"), ("s", "a")] and m.cancelled == [("s", "b"), ("s", "a")]
    assert set(res.root.children) == {"c"} and sorted(res.root.untried) == ["a", "b"]
    assert_consistent(res)


def test_early_stop_keeps_what_a_rollout_reached():
    # b's iteration (ahead of a's) has expanded sb and is rolling out when c's finishes: it backs up
    # its leaf reward; a's expansion, still in flight, is cancelled.
    m = BatchedTreeModel(edges={"s": [("a", "sa"), ("c", "sc"), ("b", "sb")], "sb": [("x", "sbx")],
                                "sbx": [("y", "sbxy")]},
                         rewards={"sc": GRASPABLE, "sb": 0.1, "sa": 0.1, "sbx": 0.3}, concurrency=3)
    res = search(m, m.start(), SearchConfig(budget=50), np.random.default_rng(0))
    assert m.submitted[:3] == [("s", "b"), ("s", "c"), ("s", "a")]
    assert res.stats.early_stopped and res.action == "c"
    assert res.root.children["b"].returns == [pytest.approx(0.1)] and "a" not in res.root.children
    assert ("s", "a") in m.cancelled
    assert_consistent(res)


def test_a_node_whose_actions_are_all_in_flight_makes_the_next_iteration_wait():
    m = BatchedTreeModel(edges={"s": [("a", "sa")], "sa": [("x", "sax")]}, rewards={"sa": 0.1, "sax": 0.2},
                         concurrency=2)
    res = search(m, m.start(), SearchConfig(budget=3, early_stop=False), np.random.default_rng(0))
    assert m.batches[0] == [("s", "a")], "the only root action is claimed: the second iteration waits"
    assert not m.cancelled
    assert res.stats.iterations == 3
    assert_consistent(res)


def test_graspable_children_are_not_sampled_in_parallel_either():
    m = BatchedTreeModel(edges={"s": [("a", "sa"), ("b", "sb")], "sa": [("x", "sax")], "sb": [("y", "sby")]},
                         rewards={"sa": GRASPABLE, "sb": 0.1}, concurrency=2)
    prior = ConstantPrior({"a": 0.9, "b": 0.8})
    search(m, m.start(), SearchConfig(budget=8, early_stop=False, max_depth=3), np.random.default_rng(0), prior)
    assert "sa" not in m.sampled and "sb" in m.sampled


@pytest.mark.parametrize("concurrency", [2, 3])
def test_parallel_more_never_returns_an_unsimulated_action(concurrency):
    # random trees under MORE's rules, early stop on: searches that stop with expansions in flight
    # (given back to untried) must still execute a simulated root action
    truncated = 0
    for seed in range(40):
        rng = np.random.default_rng(seed)
        names = [f"s{k}" for k in range(int(rng.integers(3, 7)))]
        edges = {"s": [(a, "s" + a) for a in names]}
        rewards = {"s" + a: float(rng.choice([0.0, 0.1, 0.2, GRASPABLE], p=[0.3, 0.3, 0.3, 0.1])) for a in names}
        for a in names:
            edges["s" + a] = [(a + "x", "s" + a + "x")]
            rewards["s" + a + "x"] = float(rng.choice([0.1, GRASPABLE]))
        prior = ConstantPrior({a: float(v) for a, v in zip(names, rng.uniform(0, 1.2, len(names)), strict=True)})
        m = BatchedTreeModel(edges, rewards, concurrency=concurrency)
        res = search(m, m.start(), SearchConfig(budget=8, **{**MORE, "early_stop": True}), rng, prior)
        truncated += bool(m.cancelled)
        assert res.action is None or res.action in res.root.children, f"seed {seed}: {res.action} never simulated"
        assert_consistent(res)
    assert truncated, "some searches stopped with transitions in flight"


@pytest.mark.parametrize("concurrency", [1, 2])
def test_widening_searches_on_until_a_grasp_is_in_reach(concurrency):
    # the prior's favourite a leads nowhere; b, which it ranks low, reaches a graspable state
    m = BatchedTreeModel(edges={"s": [("a", "sa"), ("b", "sb")], "sa": [("x", "sax")], "sb": [("y", "sby")]},
                         rewards={"sa": 0.1, "sax": 0.1, "sb": 0.1, "sby": GRASPABLE}, concurrency=concurrency)
    prior = ConstantPrior({"a": 0.5, "b": 0.3, "x": 0.5, "y": 0.5})
    narrow = search(m, m.start(), SearchConfig(budget=1, **MORE), np.random.default_rng(0), prior)
    assert narrow.action == "a" and narrow.stats.iterations == 1
    wide = search(m, m.start(), SearchConfig(budget=1, **MORE, widen_below=0.5, max_budget=9),
                  np.random.default_rng(0), prior)
    assert wide.action == "b" and wide.stats.iterations == 2
    assert_consistent(wide)
