"""An episode's memory (``more.planning.memory``): no planner executes a push into a state the
episode was in before, and the PPN never executes again a push it executed from the same scene."""

from __future__ import annotations

import numpy as np

from more.planning.memory import SAME_SCENE_M, EpisodeMemory, same_scene
from more.planning.model import PlanningModel
from more.planning.planners import PPNPlanner
from more.search import SearchConfig, rules, search
from more.world.analytic_grasp import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from more.world.pushes import Push
from more.world.world import World

BLUE, GREY = (tuple(c / 255 for c in PALETTE[k]) for k in (0, 5))
BOXED = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.5, 0.0475, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.5, -0.0475, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.5475, 0.0, 0.0235), (0, 0, 0))))
MORE = SearchConfig(budget=12, rules=rules.MORE, max_depth=2, early_stop=False)


class Favour:
    """A prior that scores one push 1.0 and every other 0.1."""

    def __init__(self, push) -> None:
        self.push = push

    def score(self, obs, actions) -> np.ndarray:
        return np.array([1.0 if a == self.push else 0.1 for a in actions])


def test_memory_remembers_states_and_pushes() -> None:
    a = np.zeros((3, 3))
    b = a.copy()
    b[1, 0] = SAME_SCENE_M / 2
    c = a.copy()
    c[2, 1] = 2 * SAME_SCENE_M
    assert same_scene(a, b) and not same_scene(a, c) and not same_scene(a, np.zeros((2, 3)))
    memory = EpisodeMemory()
    memory.executing(a, "p")
    memory.visit(b)  # the same scene: not a new state
    assert len(memory.states) == 1 and memory.repeats(b) and not memory.repeats(c)
    assert memory.tried(b, "p") and not memory.tried(b, "q") and not memory.tried(c, "p")


def test_a_push_near_one_executed_before_is_a_repeat() -> None:


    memory = EpisodeMemory()
    memory.executing(np.zeros((2, 3)), Push((100, 100), (100, 150), 1))
    assert memory.repeated(Push((104, 97), (101, 146), 1)), "a few pixels off: the same push"
    assert not memory.repeated(Push((100, 100), (150, 100), 1)), "another direction"
    assert not memory.repeated(Push((100, 120), (100, 170), 1)), "another start"


def _favourite(world: World) -> tuple[PlanningModel, object, object]:
    """The boxed-in case loaded; (model, its root step, a valid root push and its result)."""
    world.load(BOXED)
    model = PlanningModel(world, AnalyticGrasp(), np.random.default_rng(0), memory=EpisodeMemory())
    root = model.root(world.snapshot())
    for push in model.actions(root.state):
        out = model.simulate(root.state.snapshot, push)
        if out.valid:
            return model, root, push, out
    raise AssertionError("no valid push in the boxed-in case")


def test_more_never_executes_a_push_into_a_state_of_the_episode(world: World) -> None:
    model, root, push, out = _favourite(world)
    model.rng = np.random.default_rng(0)
    free = search(model, model.root(root.state.snapshot), MORE, np.random.default_rng(0), Favour(push))
    assert free.action == push, "the prior's favourite wins while it leads somewhere new"
    model.memory.visit(out.state.snapshot.positions())  # planted: the episode was in that state before
    model.rng = np.random.default_rng(0)
    res = search(model, model.root(root.state.snapshot), MORE, np.random.default_rng(0), Favour(push))
    assert res.action is not None and res.action != push
    assert res.root.pruned[push] == "repeats_state" and push not in res.root.children


def test_the_ppn_never_executes_a_push_twice_in_an_episode(world: World) -> None:
    model, root, push, _ = _favourite(world)
    planner = PPNPlanner(prior=Favour(push))
    snapshot, obs = root.state.snapshot, root.observation
    first = planner.plan(model, snapshot, np.random.default_rng(3), obs)
    assert first.action == push
    moved = snapshot.positions() + 0.01  # planted: executed before from a scene 1 cm away (an A B A' loop)
    model.memory.executing(moved, push)
    again = planner.plan(model, snapshot, np.random.default_rng(3), obs)
    assert again.action is not None and again.action != push and again.root.pruned[push] == "repeats_push"
