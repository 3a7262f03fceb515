"""The simulated world (docs/REFERENCE.md §1-7): the PyBullet tabletop and its one pixel convention,
blocks and the floating gripper, observations (rasterised heightmaps, rendered cameras), case files
and generated suites, push candidates, and the grasp evaluator interface with its analytic evaluator.
Everything above this layer sees the world through ``World``, ``Observation`` and ``GraspEvaluator``."""

from more.world.analytic_grasp import AnalyticGrasp, AnalyticGraspConfig
from more.world.config import SimConfig
from more.world.grasp import GraspEstimate, GraspEvaluator
from more.world.motions import ActionOutcome
from more.world.observation import Observation
from more.world.workspace import WORKSPACE, Workspace
from more.world.world import Snapshot, World

__all__ = ["ActionOutcome", "AnalyticGrasp", "AnalyticGraspConfig", "GraspEstimate", "GraspEvaluator", "Observation",
           "SimConfig", "Snapshot", "WORKSPACE", "Workspace", "World"]
