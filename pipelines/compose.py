"""Library objects from composed config nodes: the one place where the entry points instantiate
(the library itself never imports Hydra)."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from omegaconf import OmegaConf, open_dict

from more.infra.stamp import digest, stamp
from more.world.cases import Case, dumps
from more.world.grasp import GraspEvaluator


def grasp_evaluators(node: Any) -> tuple[GraspEvaluator, GraspEvaluator]:
    """(execution, planning) evaluators from a ``grasp`` node with ``execution`` and ``planning``
    (``conf/evaluate.yaml``); one shared instance when both are equal (one network load)."""
    execution = instantiate(node.execution)
    planning = execution if node.planning == node.execution else instantiate(node.planning)
    return execution, planning


def case_suite(node: Any, limit: int = 0, **overrides: Any) -> list[Case]:
    """A ``conf/cases`` node's cases, the first ``limit`` of them (0: all). A generated suite with a
    size ``n`` generates only those (its case i never depends on ``n``). The node's ``suite`` names the
    suite in output folders; the rest are the generator's arguments."""
    node = copy.deepcopy(node)
    with open_dict(node):
        node.pop("suite", None)
    if limit and "n" in node:
        node.n = min(int(node.n), int(limit))
    cases = instantiate(node, **overrides)
    return cases[:limit] if limit else cases


def plain(cfg: Any, *keys: str) -> dict[str, Any]:
    """The resolved config nodes ``keys`` of ``cfg`` as plain data (for stamps)."""
    return {k: OmegaConf.to_container(cfg[k], resolve=True) if OmegaConf.is_config(cfg[k]) else cfg[k] for k in keys}


def model_inputs(config: dict[str, Any], where: str = "") -> tuple[dict[str, Path], list[str]]:
    """Every ``model_dir`` in a plain config: (``{dotted key: model.pt}``, the dotted keys), so that a
    stamp holds the weights' digest instead of the folder's name."""
    inputs, keys = {}, []
    for key, value in config.items():
        dotted = f"{where}.{key}" if where else key
        if key == "model_dir" and value:
            inputs[dotted], keys = Path(value) / "model.pt", [*keys, dotted]
        elif isinstance(value, dict):
            sub, subkeys = model_inputs(value, dotted)
            inputs.update(sub)
            keys += subkeys
    return inputs, keys


def play_stamp(cfg: Any, planner: Any, model: bool = True, code: bool = False,
               extra: dict[str, Any] | None = None) -> dict[str, Any]:
    """The stamp (``more.infra.stamp``) of episodes played by the ``planner`` node under ``cfg``'s
    simulation, grasp evaluators and episode rules (plus ``extra`` plain config). Model folders are
    left out; with ``model``, the digest of each one's weights stands for it (a copied folder stamps
    the same, a retrained model does not); a caller whose model does not exist yet (it trains it) adds
    that digest itself. ``code`` adds the version of the project's code."""
    config = {"planner": OmegaConf.to_container(planner, resolve=True), **plain(cfg, "sim", "grasp", "episode"),
              **(extra or {})}
    inputs, keys = model_inputs(config)
    return stamp(config, inputs if model else {}, drop=keys, code=code)


def run_stamp(cfg: Any, cases: list[Case], extra: tuple[str, ...] = ()) -> dict[str, Any]:
    """The stamp of an evaluation's resume log: what ``play_stamp`` says of its planner, the cases
    node (without the folder a generated suite is cached in) and the text of every case played, the
    ``extra`` config nodes (the robot stage's ``robot`` and ``perception``) and the code version."""
    node = {k: v for k, v in OmegaConf.to_container(cfg.cases, resolve=True).items() if k != "folder"}
    more = {"cases": node, "case_texts": digest([dumps(c) for c in cases]), **plain(cfg, *extra)}
    return play_stamp(cfg, cfg.planner, code=True, extra=more)


def train_config(cls: type, cfg: Any) -> Any:
    """A training config (``cls``: ``TrainConfig`` or ``PPNTrainConfig``) from a training entry
    point's ``model`` and ``train`` nodes."""
    settings = OmegaConf.to_container(cfg.train, resolve=True)
    return cls(model=cfg.model.name, model_kwargs=dict(cfg.model.kwargs), **settings)


def metrics_line(final: dict[str, Any]) -> str:
    """``key=value`` of a training run's final metrics, floats to 4 significant digits."""
    return " ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in final.items())
