"""Rerun recordings (``.rrd``) of episodes and searches. Importing this package never imports rerun:
only a ``Recorder`` does, after switching rerun's analytics off (``telemetry``).

``recorder`` (the two recorders), ``recorder3d`` (their 3-D view), ``drawing`` (colours and pad
outlines), ``scene3d`` (the 3-D view's geometry), ``tree_layout`` (search trees as node-link diagrams),
``blueprint`` (the viewer layout), ``telemetry`` (no usage data).
"""

from more.viz.blueprint import default_blueprint
from more.viz.drawing import grasp_strips, rc_to_xy
from more.viz.recorder import NullRecorder, Recorder, make_recorder
from more.viz.telemetry import disable_rerun_analytics, rerun_cli_env, rerun_executable
from more.viz.tree_layout import TreeNode, layout_tree

__all__ = ["NullRecorder", "Recorder", "TreeNode", "default_blueprint", "disable_rerun_analytics", "grasp_strips",
           "layout_tree", "make_recorder", "rc_to_xy", "rerun_cli_env", "rerun_executable"]
