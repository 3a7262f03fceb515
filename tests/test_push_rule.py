"""One rule for a valid push (``more.world.push_rule``): the verdicts, and the same push judged by
planning and by execution gets the same verdict."""

from __future__ import annotations

import numpy as np
import pytest

from more.planning.model import PlanningModel
from more.world.analytic_grasp import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from more.world.push_rule import FAULTS, push_fault
from more.world.pushes import Push
from more.world.workspace import WORKSPACE
from more.world.world import World

BLUE, GREY = (tuple(c / 255 for c in PALETTE[k]) for k in (0, 5))
X1 = WORKSPACE.bounds[0][1]


def test_verdicts() -> None:
    assert push_fault(True, "", (), (), target=0) == ""
    assert push_fault(True, "", (), (2,), target=0) == "block_off_table"
    assert push_fault(True, "", (), (0, 2), target=0) == "target_off_table", "the target's loss comes first"
    assert push_fault(True, "", (2,), (2,), target=0) == "", "a block lost before does not fault a later push"
    assert push_fault(False, "start_in_collision", (), (), target=0) == "start_in_collision"
    assert push_fault(False, "joint limit", (), (), target=0) == "refused"
    assert set(FAULTS) >= {"start_in_collision", "blowup", "target_off_table", "block_off_table"}


def _push(start_xy: tuple[float, float], end_xy: tuple[float, float]) -> Push:
    r0, c0 = (int(v) for v in WORKSPACE.world_to_pix(start_xy))
    r1, c1 = (int(v) for v in WORKSPACE.world_to_pix(end_xy))
    return Push((r0, c0), (r1, c1), label=2)


def _case(target_x: float) -> Case:
    # the target, and a grey cube by the +x side of the table
    return Case((CaseObject("cube", BLUE, (target_x, 0.0, 0.0235), (0, 0, 0)),
                 CaseObject("cube", GREY, (X1 - 0.035, 0.1, 0.0235), (0, 0, 0))))


@pytest.mark.parametrize(("target_x", "push_x", "push_y", "verdict"), [
    (0.45, X1 - 0.09, 0.1, "block_off_table"),          # the grey cube goes off the +x side
    (X1 - 0.035, X1 - 0.09, 0.0, "target_off_table"),   # the target itself does
    (0.45, 0.38, 0.0, ""),                              # the target moves 5 cm, on the table: valid
])
def test_planning_and_execution_judge_a_push_alike(target_x: float, push_x: float, push_y: float,
                                                   verdict: str) -> None:
    push = _push((push_x, push_y), (push_x + 0.1, push_y))
    with World() as execution, World() as planning:
        execution.load(_case(target_x))
        planning.load(_case(target_x))
        model = PlanningModel(planning, AnalyticGrasp(), np.random.default_rng(0))
        planned = model.simulate(execution.snapshot(), push)
        executed = execution.push(*push.to_world(execution.workspace))
    assert executed.fault == verdict
    assert planned.valid == (verdict == "") and planned.fault == verdict, "planning prunes what execution calls faulty"


def test_planning_prunes_a_push_that_changes_nothing(world: World) -> None:
    world.load(_case(0.45))
    push = _push((0.38, -0.15), (0.48, -0.15))  # through thin air
    assert world.push_can_start(*push.to_world(world.workspace))
    model = PlanningModel(world, AnalyticGrasp(), np.random.default_rng(0))
    assert model.simulate(world.snapshot(), push).fault == "no_change"


def test_a_push_starting_inside_a_block_is_refused_alike(world: World) -> None:
    world.load(_case(0.45))
    push = _push((0.45, 0.0), (0.55, 0.0))  # the fingers would start inside the target
    assert not world.push_can_start(*push.to_world(world.workspace))
    model = PlanningModel(world, AnalyticGrasp(), np.random.default_rng(0))
    assert model.simulate(world.snapshot(), push).fault == "start_in_collision"
    assert world.push(*push.to_world(world.workspace)).fault == "start_in_collision"
