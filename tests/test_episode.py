"""Episodes on the real PyBullet world: MCTS solving a hand-built case, determinism, failures."""

from __future__ import annotations

import numpy as np
import pytest

from more.evaluation.episode import EpisodeConfig, Trial, TrialSetup, run_episode
from more.planning.model import PlanningModel, reward
from more.planning.planners import TreePlanner
from more.search import SearchConfig, SearchResult, SearchStats
from more.search.types import Node, Step
from more.world import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from more.world.config import SimConfig
from more.world.pushes import Push
from more.world.suites import generated_suite
from more.world.world import Snapshot, World

BLUE = tuple(c / 255 for c in PALETTE[0])
GREY = tuple(c / 255 for c in PALETTE[5])


def obj(shape, x, y, rgb=GREY):
    return CaseObject(shape, rgb, (x, y, 0.0235), (0.0, 0.0, 0.0))


# The target cube is boxed in on +y, -y (cubes) and +x (a cube): no jaw orientation fits. The open -x
# side does not help a push (nothing can start inside the +x cube); pushing the +x cube sideways does.
ONE_WAY = Case((obj("cube", 0.5, 0.0, BLUE), obj("cube", 0.5, 0.0475), obj("cube", 0.5, -0.0475),
                obj("cube", 0.5475, 0.0)), name="one-way")


def setup(planner, grasp=None, episode: EpisodeConfig | None = None) -> TrialSetup:
    """The trial setup of these tests: the default worlds (the ``worlds`` fixture's) and the analytic grasp."""
    return TrialSetup(planner, SimConfig(), grasp or AnalyticGrasp(), episode=episode or EpisodeConfig())


@pytest.fixture(scope="module")
def worlds():
    a, b = World(), World()
    yield a, b
    a.close()
    b.close()


def test_reward_follows_the_reference_formula():
    assert reward(0.5) == pytest.approx(0.1) and reward(1.0) == pytest.approx(0.2)
    assert reward(1.05) == pytest.approx(1.2) and reward(-0.3) == 0.0


def test_mcts10_frees_a_boxed_in_target(worlds):
    execution, planning = worlds
    grasp = AnalyticGrasp()
    execution.load(ONE_WAY)
    assert grasp.evaluate(execution.observe()).score <= 0.8, "the start state must need a push"
    ep = run_episode(setup(TreePlanner(budget=10), grasp), Trial(ONE_WAY, 0, 7), execution, planning)
    assert ep.completed == 1 and ep.num_actions <= 3 and ep.num_pushes >= 1
    assert ep.grasp_successes == 1 and ep.reason == "grasped"
    first = ep.actions.split(";")[0].split()
    assert first[0] == "p"
    # the solving push moves the +x neighbour sideways: it starts beside that cube, not at the target
    r0, c0 = int(first[1]), int(first[2])
    xy = execution.workspace.pix_to_world((r0, c0))
    assert xy[0] > 0.52, f"push starts at {xy}"


def test_same_seed_same_actions(worlds):
    execution, planning = worlds
    grasp = AnalyticGrasp()
    case = generated_suite(2, 1, "adversarial", execution, grasp)[0]
    planner = TreePlanner(budget=5, search=SearchConfig(early_stop=False))
    played = setup(planner, grasp, EpisodeConfig(max_actions=3))
    a = run_episode(played, Trial(case, 0, 11), execution, planning)
    b = run_episode(played, Trial(case, 0, 11), execution, planning)
    c = run_episode(played, Trial(case, 0, 12), execution, planning)
    assert a.actions == b.actions and a.simulations == b.simulations and a.actions
    assert c.actions != a.actions or c.simulations != a.simulations


def test_planning_model_prunes_pushes_that_leave_the_workspace(worlds):
    _, planning = worlds
    planning.load(Case((obj("cube", 0.5, -0.205, BLUE),)))
    model = PlanningModel(planning, AnalyticGrasp(), np.random.default_rng(0))
    root = model.root(planning.snapshot())
    out = model.step(root.state, Push((112, 60), (112, 10), 1))  # shoves the cube off the -y edge
    assert not out.valid


def test_a_block_already_off_the_table_leaves_the_other_pushes_valid(worlds):
    _, planning = worlds
    planning.load(Case(ONE_WAY.objects + (obj("cube", 0.35, 0.15),), name="one-out"))
    state = planning.snapshot().state.copy()
    state[4, 1] = -0.26  # the extra cube lies beyond the -y edge, off the workspace
    model = PlanningModel(planning, AnalyticGrasp(), np.random.default_rng(0))
    root = model.root(Snapshot(state))
    assert planning.outside() == (4,)
    pushes = model.actions(root.state)
    # every block on the table can be pushed (each of the four has an open outer side, the target its -x
    # side): at least one candidate aimed at each, none at the block off the workspace, which no camera sees
    on_table = set(np.unique(root.state.observation.seg).tolist()) - {0}
    assert len(on_table) == 4 and {p.label for p in pushes} == on_table and len(pushes) >= 4, pushes
    # the cluster sits at the centre, 10 cm pushes keep every block on the table: each one is valid, the
    # block already off it notwithstanding
    steps = {p: model.step(root.state, p) for p in pushes}
    assert all(step.valid for step in steps.values()), {p: step.fault for p, step in steps.items() if not step.valid}


class ShoveFirst:
    """Shoves block ``index`` toward -y once (off the table), then plans with ``then``."""

    def __init__(self, index, then):
        self.index, self.then, self.shoved = index, then, False
        self.name, self.budget = then.name, then.budget

    def plan(self, model, snapshot, rng, observation):
        if self.shoved:
            return self.then.plan(model, snapshot, rng, observation)
        self.shoved = True
        rc = model.world.workspace.world_to_pix(snapshot.positions()[self.index, :2])
        push = Push((int(rc[0]), int(rc[1]) + 20), (int(rc[0]), int(rc[1]) - 30), 1)
        return SearchResult(push, 0.0, Node(Step(None), 0), SearchStats(1, 0, 0, 1, False, 0))


@pytest.mark.parametrize("workers", [1, 2])  # 2: the transitions are simulated in pool workers
def test_the_search_goes_on_after_a_block_left_the_table(worlds, workers):
    execution, planning = worlds
    case = Case(ONE_WAY.objects + (obj("cube", 0.35, -0.19),), name="one-way-edge")
    search = TreePlanner(budget=10, workers=workers)
    try:
        ep = run_episode(setup(ShoveFirst(4, search)), Trial(case, 0, 7), execution, planning)
    finally:
        search.close()
    assert 4 in execution.outside(), "the first push must send the edge cube off the table"
    assert ep.reason == "grasped" and ep.completed == 1 and ep.num_pushes >= 2, ep.actions


class ShoveOut:
    """A planner that always pushes the target toward -y (to drive it off the table)."""

    name, budget = "shove", 0

    def plan(self, model, snapshot, rng, observation):
        rc = model.world.workspace.world_to_pix(snapshot.positions()[0, :2])
        push = Push((int(rc[0]), int(rc[1]) + 20), (int(rc[0]), int(rc[1]) - 30), 1)
        root = Node(Step(None), 0)
        return SearchResult(push, 0.0, root, SearchStats(1, 0, 0, 1, False, 0))


def test_target_pushed_out_of_the_workspace_fails_the_trial(worlds):
    execution, planning = worlds
    case = Case((obj("cube", 0.5, -0.19, BLUE), obj("cube", 0.5, -0.115), obj("cube", 0.455, -0.19),
                 obj("cube", 0.545, -0.19)), name="edge")
    ep = run_episode(setup(ShoveOut()), Trial(case, 0, 0), execution, planning)
    assert ep.completed == 0 and ep.reason == "target_lost" and ep.num_pushes >= 1


def test_action_cap_ends_the_trial(worlds):
    execution, planning = worlds
    grasp = AnalyticGrasp()
    case = generated_suite(4, 1, "adversarial", execution, grasp)[0]
    ep = run_episode(setup(TreePlanner(budget=1), grasp, EpisodeConfig(max_actions=1)), Trial(case, 0, 0), execution,
                     planning)
    assert ep.num_actions == 1 and ep.completed == 0 and ep.reason == "action_cap"
