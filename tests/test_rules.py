"""The search's rule sets (``more.search.rules``): MCTS and MORE as values with their parameters bound, each
rule the formula of the paper and the reference code, and both reproducing, bit for bit, the trees
the search grew before its rules were split out of the driver (digests recorded at commit 26343f5)."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from test_more import PRIOR
from test_more import model as guided_model
from test_search import ConstantPrior, TreeModel
from test_search_parallel import batched, random_tree

from more.planning.planners import TreePlanner
from more.search import MCTS, MORE, SearchConfig, search
from more.search.rules import Rules, by_prior, mcts, more, prior_plus_best_return
from more.search.types import Node, Step

ROOT = Path(__file__).resolve().parents[1]

GOLDEN = {
    "random-mcts-w1-b30": "9a3f44285978b3ab",
    "random-mcts-w1-b50": "2993d162ee602f45",
    "random-mcts-w2-b30": "4c99cc0e18c61d82",
    "random-mcts-w2-b50": "e37c3ad57729c95f",
    "random-more-w1-b30": "fe9879cd251ef97e",
    "random-more-w1-b50": "20d8b794b23572f1",
    "random-more-w2-b30": "646f21e28ad141e0",
    "random-more-w2-b50": "fa1c4846a94aed3f",
    "guided-more-w1-b30": "7e772c9d0ef7e4f7",
    "guided-more-w1-b50": "74ea815ff9c0399b",
    "guided-more-w2-b30": "cb5ef7568e18106d",
    "guided-more-w2-b50": "e4c651a466962e66",
    "guided-mcts-w1-b30": "132fe24e72e7a277",
    "guided-mcts-w1-b50": "d937edf879319992",
    "guided-mcts-w2-b30": "e1b5f0737921e019",
    "guided-mcts-w2-b50": "86d70491b212b535",
}
"""Tree digests (uids, visits, returns, priors, action, value) of the search before the split."""


def digest(res) -> str:
    rows = [(n.uid, n.visits, [float(v).hex() for v in n.returns], float(n.prior).hex()) for n in res.root.iter_nodes()]
    return hashlib.sha1(json.dumps([rows, repr(res.action), float(res.value).hex()]).encode()).hexdigest()[:16]


@pytest.mark.parametrize("key", sorted(GOLDEN))
def test_rule_sets_reproduce_the_trees_of_the_search_before_the_split(key):
    name, kind, width, budget = key.split("-")
    make = random_tree if name == "random" else guided_model
    width, budget = int(width[1:]), int(budget[1:])
    extra = dict(rules=MORE, max_depth=2) if kind == "more" else {}
    cfg = SearchConfig(budget=budget, early_stop=budget == 50, **extra)
    m = make() if width == 1 else batched(make(), width)
    res = search(m, m.start(), cfg, np.random.default_rng(3), PRIOR if kind == "more" else None)
    assert digest(res) == GOLDEN[key]


def test_rule_sets_are_values_with_their_parameters():
    assert SearchConfig().rules is MCTS and not MCTS.uses_prior and MORE.uses_prior
    assert repr(mcts(c=0.5, top_m=4)) != repr(MCTS) and repr(mcts()) == repr(MCTS), "parameters travel with it"
    assert "ucb(c=2.0, top_m=10)" in repr(MCTS) and "0x" not in repr(MORE), "a stable repr, no addresses"
    with pytest.raises(TypeError, match="must be a Rules value"):
        SearchConfig(rules="more")
    with pytest.raises(ValueError, match="top_m must be >= 1"):
        more(top_m=0)


def test_a_third_rule_set_needs_no_driver_change():
    """A planted rule set, made here from plain functions: the driver applies it as it is. It
    descends into the child of the lowest prior and executes the root action of the lowest prior,
    so its choice is known: 'a' (prior 0.1) where MORE, on the same prior, executes 'c' (0.9)."""
    prior = ConstantPrior({"a": 0.1, "b": 0.5, "c": 0.9, "x": 0.2, "y": 0.2, "z": 0.2})
    seen = []

    def lowest_prior(root, prior_of):
        seen.append(sorted(root.children))
        return {a: -prior_of(a) for a in root.children}

    contrary = Rules("contrary", uses_prior=True, score=lambda child: -child.prior, expands_first=lambda p, best: True,
                     order=lambda actions, prior_of: list(actions), rollout=lambda actions, prior_of, rng: actions[0],
                     final=lowest_prior)
    m = TreeModel(edges={"s": [("a", "sa"), ("b", "sb"), ("c", "sc")], "sa": [("x", "sax")], "sb": [("y", "sby")],
                         "sc": [("z", "scz")]}, rewards={"sa": 0.1, "sb": 0.1, "sc": 0.1})
    res = search(m, m.start(), SearchConfig(budget=6, rules=contrary, max_depth=2, early_stop=False),
                 np.random.default_rng(0), prior)
    assert res.action == "a" and seen == [["a", "b", "c"]], "the planted final choice decided"
    visits = {a: c.visits for a, c in res.root.children.items()}
    assert visits["a"] > visits["b"] == visits["c"] == 1, f"its score descended into the lowest prior: {visits}"
    guided = search(m, m.start(), SearchConfig(budget=6, rules=MORE, max_depth=2, early_stop=False),
                    np.random.default_rng(0), prior)
    assert guided.action != res.action


def test_config_names_the_rule_set_by_its_factory():
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        planners = {name: compose("evaluate", overrides=[f"planner={name}"]).planner for name in ("mcts", "more")}
    searched = {name: instantiate(p.search) for name, p in planners.items()}
    assert repr(searched["mcts"].rules) == repr(MCTS) and repr(searched["more"].rules) == repr(MORE)
    assert TreePlanner(search=searched["more"]).search.rules.uses_prior


def test_expansion_order_and_final_choice_of_more():
    prior = {"a": 0.3, "b": 0.9, "c": 0.3}.__getitem__
    assert by_prior(["a", "b", "c"], prior) == ["a", "c", "b"], "best popped first; ties keep the model's order"
    root = Node(step=Step(state="s"), depth=0, untried=["c"])
    root.children["a"] = Node(step=Step(state="sa"), depth=1, action="a", parent=root, prior=0.3, returns=[0.4])
    root.children["b"] = Node(step=Step(state="sb"), depth=1, action="b", parent=root, prior=0.9, returns=[-1.0])
    root.untried = ["c", "d"]
    prior = {"a": 0.3, "b": 0.9, "c": 0.3, "d": 5.0}.__getitem__
    scores = prior_plus_best_return(root, prior)
    assert scores == {"a": pytest.approx(0.7), "b": pytest.approx(0.9)}, \
        "only simulated pushes compete: an unexpanded one never does, however high its prior"
