"""Library objects from composed config nodes: the one place where the entry points instantiate
(the library itself never imports Hydra)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from omegaconf import OmegaConf

from more.infra.stamp import stamp
from more.world.cases import Case
from more.world.grasp import GraspEvaluator


def grasp_evaluators(node: Any) -> tuple[GraspEvaluator, GraspEvaluator]:
    """(execution, planning) evaluators from a ``grasp`` node with ``execution`` and ``planning``
    (``conf/evaluate.yaml``); one shared instance when both are equal (one network load)."""
    execution = instantiate(node.execution)
    planning = execution if node.planning == node.execution else instantiate(node.planning)
    return execution, planning


def case_suite(node: Any, limit: int = 0) -> list[Case]:
    """A ``conf/cases`` node's cases, the first ``limit`` of them (0: all). A generated suite with a
    size ``n`` generates only those (its case i never depends on ``n``)."""
    node = copy.deepcopy(node)
    if limit and "n" in node:
        node.n = min(int(node.n), int(limit))
    cases = instantiate(node)
    return cases[:limit] if limit else cases


def plain(cfg: Any, *keys: str) -> dict[str, Any]:
    """The resolved config nodes ``keys`` of ``cfg`` as plain data (for stamps)."""
    return {k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k]) else cfg[k] for k in keys}


def play_stamp(cfg: Any, planner: Any, model: bool = True) -> dict[str, Any]:
    """The stamp (``more.infra.stamp``) of episodes played by the ``planner`` node under ``cfg``'s
    simulation, grasp evaluators and episode rules. The planner's model folder is left out; with
    ``model``, the digest of its weights stands for it (a copied folder stamps the same, a retrained
    model does not). A caller whose model does not exist yet (it trains it) adds that digest itself."""
    config = {"planner": OmegaConf.to_container(planner, resolve=True), **plain(cfg, "sim", "grasp", "episode")}
    model_dir = planner.prior.get("model_dir") if model and "prior" in planner else None
    inputs = {"prior": Path(model_dir) / "model.pt"} if model_dir else {}
    return stamp(config, inputs, drop=("planner.prior.model_dir",))


def train_config(cls: type, cfg: Any) -> Any:
    """A training config (``cls``: ``TrainConfig`` or ``PPNTrainConfig``) from a training entry
    point's ``model`` and ``train`` nodes."""
    settings = OmegaConf.to_container(cfg.train, resolve=True)
    return cls(model=cfg.model.name, model_kwargs=dict(cfg.model.kwargs), **settings)


def metrics_line(final: dict[str, Any]) -> str:
    """``key=value`` of a training run's final metrics, floats to 4 significant digits."""
    return " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in final.items())
