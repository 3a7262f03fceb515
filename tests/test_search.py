"""The search core on toy transition models with hand-computed ("golden") trees, as mctx tests its
search: no simulator involved."""

from __future__ import annotations

import numpy as np
import pytest

from more.search import SearchConfig, Step, rules, search

GRASPABLE = 1.2  # reward of a graspable state: 0.2 * 1 + 1


class TreeModel:
    """States are names; ``edges[state]`` lists (action, next state) in candidate order; rewards
    per state; a state of reward 1.2 is graspable; ``invalid`` actions fail to simulate."""

    def __init__(self, edges: dict[str, list[tuple[str, str]]], rewards: dict[str, float],
                 invalid: frozenset[tuple[str, str]] = frozenset()) -> None:
        self.edges, self.rewards, self.invalid = edges, rewards, invalid
        self.calls: list[tuple[str, str]] = []
        self.sampled: list[str] = []

    def start(self, name: str = "s") -> Step:
        return self._step(name)

    def _step(self, name: str) -> Step:
        r = self.rewards.get(name, 0.0)
        return Step(state=name, observation=name, reward=r, graspable=r >= GRASPABLE)

    def actions(self, state: str) -> list[str]:
        self.sampled.append(state)
        return [a for a, _ in self.edges.get(state, [])]

    def step(self, state: str, action: str) -> Step:
        self.calls.append((state, action))
        if (state, action) in self.invalid:
            return Step(state=None, valid=False)
        return self._step(dict(self.edges[state])[action])


def golden_model() -> TreeModel:
    # s --a--> sa --y--> say (graspable); s --b--> sb --x--> sbx (dead end)
    return TreeModel(edges={"s": [("a", "sa"), ("b", "sb")], "sa": [("y", "say")], "sb": [("x", "sbx")]},
                     rewards={"s": 0.0, "sa": 0.2, "sb": 0.1, "sbx": 0.2, "say": GRASPABLE})


def run(model: TreeModel, **cfg) -> object:
    return search(model, model.start(), SearchConfig(**cfg), np.random.default_rng(0))


def test_golden_tree_after_two_iterations():
    m = golden_model()
    res = run(m, budget=2, early_stop=False)
    root = res.root
    # iteration 1 pops the last candidate (b), rolls out to sbx: max(0.1, 0.5 * 0.2) = 0.1
    # iteration 2 expands a, rolls out to say: max(0.2, 0.5 * 1.2) = 0.6
    assert list(root.children) == ["b", "a"]
    assert root.children["b"].returns == [pytest.approx(0.1)] and root.children["a"].returns == [pytest.approx(0.6)]
    assert root.returns == [pytest.approx(0.05), pytest.approx(0.3)] and root.visits == 2
    assert res.action == "a" and res.value == pytest.approx(0.6)
    assert res.stats.simulations == 4 == len(m.calls) and res.stats.iterations == 2


def test_golden_tree_third_iteration_descends_by_ucb_and_reuses_the_cache():
    m = golden_model()
    res = run(m, budget=3, early_stop=False)
    sa = res.root.children["a"]
    # UCB at the root: a 0.6 + 2 sqrt(ln 2) beats b 0.1 + 2 sqrt(ln 2); sa expands y from the cache
    assert list(sa.children) == ["y"] and sa.children["y"].returns == [pytest.approx(1.2)]
    assert sa.returns == [pytest.approx(0.6), pytest.approx(0.6)]
    assert len(m.calls) == 4, "the rollout already simulated (sa, y): no new simulation"
    assert res.path == ("a", "y")


def test_budget_is_respected_and_simulations_are_counted():
    m = golden_model()
    res = run(m, budget=7, early_stop=False)
    assert res.stats.iterations == 7 and res.root.visits == 7
    assert res.stats.simulations == len(m.calls) == len(set(m.calls))


def test_early_stop_at_level_two_once_the_root_is_fully_expanded():
    m = golden_model()
    assert run(m, budget=50).stats.iterations == 3  # say (level 2) found at iteration 3
    assert run(m, budget=50).stats.early_stopped
    assert run(m, budget=10, early_after=5).stats.iterations == 7  # flag set at 3, stop only after 5
    res = run(m, budget=10, early_stop=False)
    assert res.stats.iterations == 10 and not res.stats.early_stopped


def test_early_stop_at_level_one_while_the_root_has_untried_actions():
    m = TreeModel(edges={"s": [("a", "sa"), ("b", "sb"), ("c", "sc")]},
                  rewards={"sc": GRASPABLE, "sb": 0.1, "sa": 0.1})
    res = run(m, budget=50)
    assert res.stats.iterations == 1 and res.stats.early_stopped and res.action == "c"


def test_no_early_stop_when_the_graspable_state_is_deeper():
    chain = {"s": [("a", "1")], "1": [("a", "2")], "2": [("a", "3")]}
    m = TreeModel(edges=chain, rewards={"3": GRASPABLE})
    res = run(m, budget=6)
    assert not res.stats.early_stopped and res.stats.iterations == 6
    assert res.value == pytest.approx(GRASPABLE * 0.5 ** 2)  # seen from level 1: two steps to go


def test_max_depth_bounds_branches_and_rollouts():
    chain = {str(i): [("a", str(i + 1))] for i in range(10)}
    m = TreeModel(edges={"s": [("a", "0")], **chain}, rewards={"9": GRASPABLE})
    res = run(m, budget=20, max_depth=4, early_stop=False)
    assert res.stats.max_depth_reached <= 4
    assert {s for s, _ in m.calls} == {"s", "0", "1", "2"}, "no push is simulated from depth 4"
    assert res.value == 0.0, "the graspable state lies beyond the depth limit"


def test_invalid_actions_are_pruned_and_never_chosen():
    m = TreeModel(edges={"s": [("a", "sa"), ("b", "sb")]}, rewards={"sa": 0.1, "sb": GRASPABLE},
                  invalid=frozenset({("s", "b")}))
    res = run(m, budget=5)
    assert res.action == "a" and "b" not in res.root.children
    assert res.stats.invalid == 1 and m.calls.count(("s", "b")) == 1


def test_no_valid_action_gives_no_action():
    m = TreeModel(edges={"s": [("a", "sa")]}, rewards={}, invalid=frozenset({("s", "a")}))
    res = run(m, budget=5)
    assert res.action is None and res.stats.iterations == 5


def test_random_rollouts_are_seeded():
    edges = {"s": [(str(k), f"n{k}") for k in range(4)]}
    for k in range(4):
        edges[f"n{k}"] = [(str(j), f"n{k}{j}") for j in range(4)]
    rewards = {f"n{k}{j}": 0.1 * ((k * 7 + j * 3) % 5) for k in range(4) for j in range(4)}
    runs = []
    for seed in (1, 1, 2):
        m = TreeModel(edges, rewards)
        search(m, m.start(), SearchConfig(budget=6, early_stop=False), np.random.default_rng(seed))
        runs.append(m.calls)
    assert runs[0] == runs[1] and runs[0] != runs[2]


class ConstantPrior:
    def __init__(self, values: dict[str, float]) -> None:
        self.values = values
        self.scored: list[str] = []

    def score(self, observation, actions):
        self.scored.append(observation)
        return np.array([self.values.get(a, 0.0) for a in actions])


def test_prior_orders_expansion_and_wins_the_final_choice_alone():
    m = TreeModel(edges={"s": [("a", "sa"), ("b", "sb"), ("c", "sc")]}, rewards={"sa": 0.1, "sb": 0.1, "sc": 0.1})
    cfg = SearchConfig(budget=1, rules=rules.MORE, max_depth=2)
    res = search(m, m.start(), cfg, np.random.default_rng(0), ConstantPrior({"a": 0.9, "b": 0.2, "c": 0.5}))
    assert m.calls[0] == ("s", "a"), "expansion follows the prior's ranking"
    assert res.action == "a" and res.value == pytest.approx(0.9 + 0.1)


@pytest.mark.parametrize("guided", [False, True])
def test_a_graspable_state_is_never_sampled_nor_scored(guided):
    """A terminal (graspable) child is never expanded, so its candidates are not sampled and (MORE)
    not scored by the prior: the reference pre-expands it anyway (docs/REFERENCE.md §14, item 7)."""
    m = TreeModel(edges={"s": [("a", "sa"), ("b", "sb")], "sa": [("x", "sax")], "sb": [("y", "sby")]},
                  rewards={"sa": GRASPABLE, "sb": 0.1})
    prior = ConstantPrior({"a": 0.9, "b": 0.8})  # a's Q_guide falls below 0.8 after 5 visits: b is next
    cfg = dict(rules=rules.MORE, max_depth=3) if guided else dict(max_depth=3)
    res = search(m, m.start(), SearchConfig(budget=8, early_stop=False, **cfg), np.random.default_rng(0), prior)
    assert ("s", "a") in m.calls and res.root.children["a"].step.graspable
    assert "sa" not in m.sampled and "sb" in m.sampled
    if guided:
        assert "sa" not in prior.scored and "sb" in prior.scored
