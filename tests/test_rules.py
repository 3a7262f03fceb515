"""The search's rule sets (``more.search.rules``): MCTS and MORE as values selected by name, each
rule the formula of the paper and the reference code, and both reproducing, bit for bit, the trees
the search grew before its rules were split out of the driver (digests recorded at commit 26343f5)."""

from __future__ import annotations

import hashlib
import json
import math

import numpy as np
import pytest
from test_more import PRIOR
from test_more import model as guided_model
from test_search_parallel import batched, random_tree

from more.planning.planners import TreePlanner
from more.search import MCTS, MORE, SearchConfig, search
from more.search.rules import ChildView, by_prior, named, prior_plus_best_return, q_guide, ucb
from more.search.types import Node, Step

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
    extra = dict(c=0.0, top_m=3, max_depth=2) if kind == "more" else {}
    cfg = SearchConfig(budget=budget, rules=kind, early_stop=budget == 50, **extra)
    m = make() if width == 1 else batched(make(), width)
    res = search(m, m.start(), cfg, np.random.default_rng(3), PRIOR if kind == "more" else None)
    assert digest(res) == GOLDEN[key]


def test_rule_sets_are_selected_by_name():
    assert SearchConfig().rules == "mcts" and named("mcts") is MCTS and named("more") is MORE
    assert not MCTS.uses_prior and MORE.uses_prior
    m = random_tree()
    with pytest.raises(ValueError, match="unknown search rules 'greedy'; known: mcts, more"):
        search(m, m.start(), SearchConfig(rules="greedy"), np.random.default_rng(0))
    with pytest.raises(ValueError, match="unknown search rules 'greedy'"):
        TreePlanner(search=SearchConfig(rules="greedy"))


def test_selection_scores_follow_the_formulas():
    cfg = SearchConfig(c=2.0, top_m=2)
    child = ChildView(returns=[0.6, 0.2, 0.1], visits=3, prior=0.5, parent_visits=4)
    assert ucb(child, cfg) == pytest.approx((0.6 + 0.2) / 2 + 2.0 * math.sqrt(math.log(4) / 3))
    more = SearchConfig(rules="more", c=0.0, top_m=3)
    assert q_guide(child, more) == pytest.approx((0.5 + 0.6 + 0.2 + 0.1) / 4)
    assert q_guide(ChildView([], 0, 0.7, 0), more) == pytest.approx(0.7), "an unvisited child scores its prior"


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
