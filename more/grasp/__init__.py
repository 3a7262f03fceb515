"""Grasp evaluators: map an observation to the best top-down grasp and its score (reference-facts §7)."""

from more.grasp.analytic import AnalyticGrasp, AnalyticGraspConfig
from more.grasp.base import GraspEstimate, GraspEvaluator


def build_evaluators(cfg) -> tuple[GraspEvaluator, GraspEvaluator]:
    """(execution, planning) evaluators from a ``grasp`` config with ``execution`` and ``planning``
    nodes (conf/evaluate.yaml); one shared instance when both nodes are equal (one network load)."""
    from hydra.utils import instantiate  # noqa: PLC0415  (keeps `import more.grasp` light)

    execution = instantiate(cfg.execution)
    planning = execution if cfg.planning == cfg.execution else instantiate(cfg.planning)
    return execution, planning


__all__ = ["GraspEstimate", "GraspEvaluator", "AnalyticGrasp", "AnalyticGraspConfig", "build_evaluators"]
