"""Grasp evaluators: map an observation to the best top-down grasp and its score (reference-facts §7)."""

from more.grasp.analytic import AnalyticGrasp, AnalyticGraspConfig
from more.grasp.base import GraspEstimate, GraspEvaluator

__all__ = ["GraspEstimate", "GraspEvaluator", "AnalyticGrasp", "AnalyticGraspConfig"]
