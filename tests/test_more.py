"""MORE's guided search (docs/REFERENCE.md §9) on a toy model with hand-computed trees, and on a
hand-built physical case through the real planning world."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from test_search import GRASPABLE, ConstantPrior, TreeModel

from more.planning.model import PlanningModel
from more.search import SearchConfig, rules, search
from more.world.analytic_grasp import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject

ROOT = Path(__file__).resolve().parents[1]
MORE = dict(rules=rules.MORE, max_depth=2, early_stop=True, early_after=-1)


def model() -> TreeModel:
    return TreeModel(edges={"s": [("a", "sa"), ("b", "sb"), ("c", "sc")], "sa": [("x", "sax")],
                            "sb": [("y", "sby")], "sc": [("z", "scz")]},
                     rewards={"sa": 0.1, "sb": 0.2, "sc": 0.1, "sax": GRASPABLE, "sby": 0.1, "scz": 0.1})


PRIOR = ConstantPrior({"a": 0.9, "b": 0.2, "c": 0.5, "x": 0.3, "y": 0.1, "z": 0.4})


def test_golden_guided_tree():
    m = model()
    res = search(m, m.start(), SearchConfig(budget=6, **MORE), np.random.default_rng(0), PRIOR)
    # 1: expand a (best prior), greedy rollout a -> x: max(0.1, 0.5 * 1.2) = 0.6
    # 2-5: a's Q_guide (0.9 + best 3 of [0, 0.6, ...]) / (1 + N) = 0.75, 0.7, 0.675, 0.54 >= c's prior 0.5
    #      -> descend into a (its child x comes from the cache, then is revisited: 1.2 each time)
    # 6: (0.9 + 1.8) / 6 = 0.45 < 0.5: expand c, rollout c -> z: max(0.1, 0.05) = 0.1
    assert m.calls == [("s", "a"), ("sa", "x"), ("s", "c"), ("sc", "z")]
    sa = res.root.children["a"]
    assert sa.visits == 5 and sa.returns == [pytest.approx(0.6)] * 5
    assert sa.children["x"].returns == [pytest.approx(1.2)] * 4
    assert res.root.children["c"].returns == [pytest.approx(0.1)] and "b" not in res.root.children
    # final: Q_best = prior + max return: a 0.9 + 0.6, c 0.5 + 0.1, unexpanded b on its prior 0.2
    assert res.action == "a" and res.value == pytest.approx(1.5)
    assert res.stats.iterations == 6 and res.stats.simulations == 4


def test_budget_is_respected():
    for budget in (1, 3, 10):
        m = model()
        res = search(m, m.start(), SearchConfig(budget=budget, **MORE), np.random.default_rng(0), PRIOR)
        assert res.stats.iterations <= budget and res.root.visits == res.stats.iterations


def test_constant_prior_expands_breadth_first_in_the_samplers_order():
    """Documented behaviour: with equal priors the ranking keeps the model's order (the last candidate
    first, as plain MCTS pops them), and every unexpanded sibling (score = prior 0.5) beats an expanded
    one whose Q_guide (0.5 + returns) / 2 is below 0.5."""
    m = model()
    flat = ConstantPrior(dict.fromkeys("abcxyz", 0.5))
    search(m, m.start(), SearchConfig(budget=3, **MORE), np.random.default_rng(0), flat)
    assert m.calls == [("s", "c"), ("sc", "z"), ("s", "b"), ("sb", "y"), ("s", "a"), ("sa", "x")]


def test_config_composes_to_the_reference_settings():
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=["planner=more", "planner.budget=20"])
    s = instantiate(cfg.planner.search)
    assert (s.rules.name, s.rules.score.keywords, s.max_depth, s.early_after) == ("more", {"top_m": 3}, 2, -1)
    assert repr(s.rules) == repr(rules.MORE), "the config's rule set is the reference's MORE"
    assert cfg.out == "runs/manual/evaluate/hard/more-20" and cfg.planner.prior.model_dir == "runs/train_ppn/stage2"


class Recording:
    """Wraps the planning model and records the actions it simulates from the root."""

    def __init__(self, inner: PlanningModel) -> None:
        self.inner, self.root_state, self.root_calls = inner, None, []

    def actions(self, state):
        return self.inner.actions(state)

    def step(self, state, action):
        if state is self.root_state:
            self.root_calls.append(action)
        return self.inner.step(state, action)


class ColumnPrior:
    """Prefers pushes that start further right (larger column): an arbitrary, known ranking."""

    def score(self, observation, actions):
        return np.array([a.start[1] / 224 for a in actions])


def test_guided_search_on_a_boxed_in_case_follows_the_prior(world):
    blue, grey = tuple(c / 255 for c in PALETTE[0]), tuple(c / 255 for c in PALETTE[5])
    case = Case((CaseObject("cube", blue, (0.5, 0.0, 0.0235), (0, 0, 0)),
                 CaseObject("cube", grey, (0.5, 0.0475, 0.0235), (0, 0, 0)),
                 CaseObject("cube", grey, (0.5, -0.0475, 0.0235), (0, 0, 0)),
                 CaseObject("cube", grey, (0.5475, 0.0, 0.0235), (0, 0, 0))))
    world.load(case)
    inner = PlanningModel(world, AnalyticGrasp(), np.random.default_rng(0))
    rec = Recording(inner)
    root = inner.root(world.snapshot())
    rec.root_state = root.state
    candidates = inner.actions(root.state)
    inner.rng = np.random.default_rng(0)  # the search samples the root again: same candidates
    # no early stop, so the budget decides how far the root is expanded
    cfg = SearchConfig(budget=20, **{**MORE, "early_stop": False})
    res = search(rec, root, cfg, np.random.default_rng(0), ColumnPrior())
    assert res.stats.iterations == 20 and res.root.visits == 20 and res.action is not None
    assert len(rec.root_calls) >= 2
    ranked = sorted(candidates, key=lambda a: -a.start[1])
    assert rec.root_calls[0] == ranked[0], "the first expansion is the prior's favourite"
    cols = [a.start[1] for a in rec.root_calls]
    assert cols == sorted(cols, reverse=True), "root children are expanded in the prior's order"
