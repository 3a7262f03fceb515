"""Grasping like the paper (issue 19): the execution and planning evaluators are chosen apart, an
episode goes on when they disagree (never a ``no_push`` ending while a push exists), a failed grasp
is an action and the trial goes on, and a trained tiny GPN grasps a free target."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import torch
from hydra import compose, initialize_config_dir

from more.evaluation.episode import EpisodeConfig, Trial, TrialSetup, run_episode
from more.learning.gpn.evaluator import GPNGrasp
from more.learning.gpn.net import build_gpn
from more.planning.planners import TreePlanner
from more.search import SearchConfig
from more.world import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from more.world.config import SimConfig
from more.world.world import World
from pipelines.compose import grasp_evaluators

ROOT = Path(__file__).resolve().parents[1]
BLUE = tuple(c / 255 for c in PALETTE[0])
GREY = tuple(c / 255 for c in PALETTE[5])
LOOSE = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),
              CaseObject("rect", GREY, (0.62, 0.12, 0.0235), (0, 0, 0.4))), name="loose")
BOXED = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.5, 0.0475, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.5, -0.0475, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.5475, 0.0, 0.0235), (0, 0, 0)),
              CaseObject("cube", GREY, (0.4525, 0.0, 0.0235), (0, 0, 0))), name="boxed")


def gpn_scoring(value: float) -> GPNGrasp:
    """A real GPN whose every score is ``value`` (its last layer zeroed, its bias set): 0 never
    grasps, 2 always tries."""
    torch.manual_seed(0)
    model = build_gpn("gpn_fast", width=16, fpn_channels=32)
    last = [m for m in model.modules() if isinstance(m, torch.nn.Conv2d)][-1]
    torch.nn.init.zeros_(last.weight)
    torch.nn.init.constant_(last.bias, value)
    return GPNGrasp.from_module(model, post_checks="none", device="cpu")


@pytest.fixture(scope="module")
def worlds():
    with World() as execution, World() as planning:
        yield execution, planning


def play(case, grasp, planning_grasp, worlds, **episode):
    planner = TreePlanner(budget=4, search=SearchConfig(max_depth=2))
    return run_episode(TrialSetup(planner, SimConfig(), grasp, planning_grasp, EpisodeConfig(**episode)),
                       Trial(case, 0, 3), *worlds)


def test_the_evaluators_disagree_and_the_episode_goes_on(worlds):
    """The analytic planning evaluator calls the loose target graspable, the executing network never
    will: the search still plans pushes (its root is never terminal) instead of ending ``no_push``."""
    never = gpn_scoring(0.0)
    analytic = AnalyticGrasp()
    with World() as w:
        w.load(LOOSE)
        obs = w.observe()
        assert analytic.evaluate(obs).score > 1.0 and never.evaluate(obs).score < 0.8
    ep = play(LOOSE, never, analytic, worlds, max_actions=3)
    assert ep.reason != "no_push" and ep.decisions >= 1 and ep.num_pushes >= 1
    grasped = play(LOOSE, never, analytic, worlds, max_actions=3, disagreement="grasp")
    assert grasped.reason == "grasped" and grasped.grasp_attempts == 1 and grasped.num_pushes == 0


def test_a_failed_grasp_is_an_action_and_the_trial_goes_on(worlds):
    """A network that always tries grasps the boxed-in target, fails, and tries again: every attempt
    counts as an action (the paper's count) until the cap."""
    ep = play(BOXED, gpn_scoring(2.0), AnalyticGrasp(), worlds, max_actions=3)
    assert ep.grasp_attempts == 3 and ep.grasp_successes == 0 and ep.num_actions == 3
    assert ep.reason == "action_cap" and ep.actions.count("g ") == 3


def test_execution_and_planning_evaluators_compose_independently(tmp_path):
    folder = tmp_path / "gpn"
    folder.mkdir()
    torch.save(build_gpn("gpn_fast").state_dict(), folder / "model.pt")
    (folder / "model.json").write_text('{"model": "gpn_fast", "kwargs": {}}')
    gpn = [f"grasp.execution.model_dir={folder}", "grasp.execution.device=cpu"]
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        mixed = compose("evaluate", overrides=["grasp@grasp.execution=gpn_checked", "grasp@grasp.planning=analytic",
                                                 *gpn])
        both = compose("evaluate", overrides=["grasp@grasp.execution=gpn", "grasp@grasp.planning=gpn", *gpn,
                                              f"grasp.planning.model_dir={folder}", "grasp.planning.device=cpu"])
    execution, planning = grasp_evaluators(mixed.grasp)
    assert isinstance(execution, GPNGrasp) and execution.post_checks == "stable" and isinstance(planning, AnalyticGrasp)
    one, other = grasp_evaluators(both.grasp)
    assert one is other and isinstance(one, GPNGrasp) and one.post_checks == "none", "equal nodes: one network"


@pytest.mark.slow  # trains a GPN for 1.5 min
def test_a_trained_tiny_gpn_grasps_a_free_target(tmp_path, world):
    """Trained a few epochs on a handful of simulated grasp trials, the network alone (no post-checks)
    picks a grasp on a free target that the simulator executes successfully."""
    from more.learning.gpn.data import CollectConfig, collect  # noqa: PLC0415
    from more.learning.gpn.train import TrainConfig, train  # noqa: PLC0415

    collect(tmp_path / "data", 16, seed=4, config=CollectConfig(objects=4, trials=16), world=world, progress=False)
    train(tmp_path / "data", tmp_path / "model", TrainConfig(model="gpn_fast", model_kwargs={"width": 16,
          "fpn_channels": 32}, epochs=8, batch_size=4, lr=3e-3, val_every=4, seed=0), progress=False)
    gpn = GPNGrasp(str(tmp_path / "model"), post_checks="none", device="cpu")
    world.load(LOOSE)
    obs = world.observe()
    best = gpn.evaluate(obs)
    assert obs.seg[best.row, best.col] == obs.target_label
    assert np.hypot(best.row - 112, best.col - 112) < 8, "near the cube's centre, (0.5, 0) = pixel (112, 112)"
    assert world.grasp(best.world_xy(world.workspace), best.angle, best.surface_z(obs)).success
