"""What every training loop here shares: atomic checkpoints that resume a killed run, ``weights_only``
loading, the optimiser choice, and the per-epoch DVC metrics files (``metrics.csv`` plots,
``metrics.json`` metrics)."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable
from pathlib import Path

import torch
from torch import nn


class CheckpointError(ValueError):
    """A checkpoint that cannot be loaded; the message names the file."""


def atomic_save(obj: object, path: Path) -> None:
    """``torch.save`` to a temporary sibling, then a rename: a kill never leaves half a file."""
    tmp = path.with_name(f".{path.name}.tmp")
    torch.save(obj, tmp)
    os.replace(tmp, path)


def load_checkpoint(path: str | Path) -> dict:
    """``torch.load(weights_only=True)``; ``CheckpointError`` naming the file when unreadable."""
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # torch raises many types for a truncated or foreign file
        raise CheckpointError(f"{path}: cannot load checkpoint ({type(e).__name__}: {e})") from None


def resolve_device(device: str = "auto") -> torch.device:
    """``auto``: CUDA when present, else the CPU; anything else as given."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    return torch.device(device)


def load_trained(model_dir: str | Path, build: Callable[..., nn.Module]) -> nn.Module:
    """A trained network from a training output folder: ``model.json`` (``{"model": name, "kwargs":
    {...}}``, built with ``build(name, **kwargs)``) and ``model.pt`` (weights, ``weights_only``).
    ``CheckpointError`` naming the file when one is missing, unreadable or of another architecture."""
    folder = Path(model_dir)
    spec_path, weights = folder / "model.json", folder / "model.pt"
    try:
        spec = json.loads(spec_path.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise CheckpointError(f"{spec_path}: cannot read the model description ({e})") from None
    model = build(spec["model"], **spec.get("kwargs", {}))
    try:
        model.load_state_dict(load_checkpoint(weights))
    except RuntimeError as e:
        raise CheckpointError(f"{weights}: does not fit {spec['model']} ({e})") from None
    return model


def make_optimizer(name: str, params: Iterable[nn.Parameter], lr: float, weight_decay: float,
                   momentum: float) -> torch.optim.Optimizer:
    """``adam`` or ``sgd`` (with momentum), both with weight decay."""
    if name == "adam":
        return torch.optim.Adam(params, lr=lr, weight_decay=weight_decay)
    if name == "sgd":
        return torch.optim.SGD(params, lr=lr, momentum=momentum, weight_decay=weight_decay)
    raise ValueError(f"optimizer must be 'adam' or 'sgd', got {name!r}")


def resume(path: Path, config_text: str, model: nn.Module, opt: torch.optim.Optimizer,
           sched: torch.optim.lr_scheduler.LRScheduler) -> tuple[int, list[dict]]:
    """Load ``path`` into model, optimiser and scheduler when it exists; returns (epochs done,
    metrics history). A checkpoint written with another training config is an error."""
    if not path.is_file():
        return 0, []
    ck = load_checkpoint(path)
    if ck.get("config") != config_text:
        raise CheckpointError(f"{path}: written with another training config; remove it or use a new out")
    model.load_state_dict(ck["model"])
    opt.load_state_dict(ck["optimizer"])
    sched.load_state_dict(ck["scheduler"])
    return int(ck["epoch"]), json.loads(ck["history"])


def save_epoch(path: Path, config_text: str, model: nn.Module, opt: torch.optim.Optimizer,
               sched: torch.optim.lr_scheduler.LRScheduler, history: list[dict]) -> None:
    """The checkpoint after epoch ``len(history)``, and the metrics files next to it."""
    atomic_save({"model": model.state_dict(), "optimizer": opt.state_dict(), "scheduler": sched.state_dict(),
                 "epoch": len(history), "history": json.dumps(history), "config": config_text}, path)
    write_metrics(path.parent, history)


def write_metrics(out: Path, history: list[dict]) -> None:
    """``metrics.csv`` (one row per epoch) and ``metrics.json`` (the last epoch, without timings)."""
    cols = list(history[0])
    lines = [",".join(cols)] + [",".join(_fmt(r[c]) for c in cols) for r in history]
    (out / ".metrics.csv.tmp").write_text("\n".join(lines) + "\n")
    os.replace(out / ".metrics.csv.tmp", out / "metrics.csv")
    last = {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
            for k, v in history[-1].items() if k != "seconds"}
    (out / ".metrics.json.tmp").write_text(json.dumps(last, indent=2) + "\n")
    os.replace(out / ".metrics.json.tmp", out / "metrics.json")


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) and math.isfinite(v) else ("" if isinstance(v, float) else str(v))
