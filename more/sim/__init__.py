"""PyBullet world: blocks, floating gripper, heightmaps, snapshots (reference-facts §1-5)."""

from more.sim.config import SimConfig
from more.sim.observation import Observation
from more.sim.workspace import WORKSPACE, Workspace
from more.sim.world import ActionOutcome, Snapshot, World

__all__ = ["SimConfig", "Observation", "WORKSPACE", "Workspace", "World", "Snapshot", "ActionOutcome"]
