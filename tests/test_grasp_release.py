"""A grasp puts down what it does not hold, as a real force-limited gripper does: the pads never snap
shut on a slipping block (which shot blocks out of the workspace), a block counts as held only
between both pads, and whatever still rests on the pads after a failed lift is set down before the
gripper leaves (``more.world.world.World.grasp``)."""

from __future__ import annotations

import numpy as np

from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject, loads
from more.world.config import SimConfig
from more.world.grasp import GraspEstimate
from more.world.pushes import Push
from more.world.world import World

BLUE = tuple(c / 255 for c in PALETTE[0])

ADV_011 = """\
cylinder.urdf 0.3058823529411765 0.4745098039215686 0.6549019607843137 0.5336965028487786 5.863882413727037e-05 0.0235 0.0 0.0 -2.1976053139145426
concave.urdf 0.9294117647058824 0.788235294117647 0.2823529411764706 0.5590711765027441 0.021061007384822236 0.0235 0.0 0.0 2.1654320259482107
triangle.urdf 0.6901960784313725 0.47843137254901963 0.6313725490196078 0.5036962829413364 -0.028187789391004057 0.0235 0.0 0.0 3.090063557358019
half-cube.urdf 1.0 0.3411764705882353 0.34901960784313724 0.500489465640097 0.034704519384361886 0.0235 0.0 0.0 -2.7252405671421625
half-cube.urdf 1.0 0.615686274509804 0.6549019607843137 0.607738447315833 -0.022832199627223392 0.0235 0.0 0.0 -0.45073371012407115
"""
"""adv-011 of the generated hard suite (seed 0), where every MCTS and MORE trial lost its target: after
the push ``p 136 89 144 138`` the analytic evaluator's grasp ``g 129 150 6`` squeezed the cylinder out
of the pads, which threw it 8 cm sideways and 18 cm up; counted as lifted, it was taken off the table."""


def test_the_adv_011_grasp_never_loses_its_target():
    with World() as world:
        world.load(loads(ADV_011, source="adv-011.txt"))
        assert world.push(*Push((136, 89), (144, 138), 0).to_world(world.workspace)).valid
        obs = world.observe()
        est = GraspEstimate(1.125, 129, 150, 6)
        before = world.positions()
        out = world.grasp(est.world_xy(world.workspace), est.angle, est.surface_z(obs))
        after = world.positions()
    assert out.valid
    if out.success:  # retrieved: it left the table held between the pads
        assert out.held == (0,)
    else:  # or it is still on the table, where the grasp began
        assert 0 not in out.outside and np.linalg.norm(after[0, :2] - before[0, :2]) < 0.05
    others = [i for i in range(1, len(before)) if i not in out.held]
    assert not set(others) & set(out.outside), "no other block left the workspace"


def test_a_block_the_lift_does_not_hold_is_set_down_not_dropped_or_thrown():
    """A cube lifted between the pads but below the (here unreachable) success height is not held:
    the pads open where they are and it falls back by the table, never flung by the gripper's exit."""
    cube = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),))
    with World(SimConfig(grasp_success_height=0.45)) as world:
        world.load(cube)
        out = world.grasp((0.5, 0.0), 0.0, 0.045)
        pos = world.positions()[0]
    assert out.valid and not out.success and out.held == ()
    assert abs(pos[2] - 0.0225) < 0.005, "back on the table, upright"
    assert np.linalg.norm(pos[:2] - (0.5, 0.0)) < 0.05 and out.outside == ()


def test_a_held_block_is_between_both_pads():
    cube = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),))
    with World() as world:
        world.load(cube)
        out = world.grasp((0.5, 0.0), 0.0, 0.045)
    assert out.success and out.held == (0,) and out.outside == (0,)
