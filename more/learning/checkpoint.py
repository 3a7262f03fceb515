"""What every training loop here shares: atomic checkpoints that resume a killed run, ``weights_only``
loading, the optimiser choice, and the per-epoch DVC metrics files (``metrics.csv`` plots,
``metrics.json`` metrics)."""

from __future__ import annotations

import io
import json
import math
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import torch
from torch import nn

from more.infra.atomic import write_bytes, write_json, write_text


class CheckpointError(ValueError):
    """A checkpoint that cannot be loaded; the message names the file."""


def atomic_save(obj: object, path: Path) -> None:
    """``torch.save``, atomically (``more.infra.atomic``): a kill never leaves half a file. Saved to
    memory first: ``torch.save`` to a path writes that (temporary, random) name into the archive, so
    equal weights gave files of different bytes and DVC hashes."""
    buffer = io.BytesIO()
    torch.save(obj, buffer)
    write_bytes(path, buffer.getvalue())


def start_run(out: str | Path, threads: int, seed: int) -> Path:
    """The output folder (created), torch's thread count (0: torch's default), deterministic algorithms
    and the seed of a training run."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if threads:
        torch.set_num_threads(threads)
    # Without it a CPU training is not repeatable: the backward of indexing with repeated indices (the
    # per-state PPN reads many children at one start pixel) accumulates in thread order, so two runs
    # of one config drifted apart (3e-8 after 15 steps, another top-3 agreement after 6 epochs).
    torch.use_deterministic_algorithms(True, warn_only=True)
    torch.manual_seed(seed)
    return out


def load_checkpoint(path: str | Path) -> dict:
    """``torch.load(weights_only=True)``; ``CheckpointError`` naming the file when unreadable."""
    try:
        return torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # torch raises many types for a truncated or foreign file
        raise CheckpointError(f"{path}: cannot load checkpoint ({type(e).__name__}: {e})") from None


class DeviceError(ValueError):
    """A device setting this machine cannot honour; the message says what to change."""


def resolve_device(device: str = "auto") -> torch.device:
    """The ``device`` setting (``auto``: CUDA when present, else the CPU; ``cpu``; ``cuda`` or
    ``cuda:N``) as a torch device; ``DeviceError`` for ``cuda`` on a machine or a torch build without it."""
    if device == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        dev = torch.device(device)
    except RuntimeError as e:
        raise DeviceError(f"device={device!r}: not a device (auto | cpu | cuda | cuda:N): {e}") from None
    if dev.type == "cuda" and not torch.cuda.is_available():
        build = f"torch {torch.__version__}, " + ("built without CUDA" if torch.version.cuda is None
                                                  else f"CUDA {torch.version.cuda}, no GPU visible")
        raise DeviceError(f"device={device!r} but this machine has no usable CUDA device ({build}); use "
                          "device=auto or cpu, or install a CUDA build: make setup TORCH_INDEX=<a PyTorch CUDA index>")
    return dev


def save_trained(out: Path, model: nn.Module, name: str, kwargs: dict) -> None:
    """A trained network into a training output folder: ``model.pt`` (weights) and ``model.json``
    (``{"model": name, "kwargs": kwargs}``), both atomically; read back by ``load_trained``."""
    atomic_save(model.state_dict(), out / "model.pt")
    write_json(out / "model.json", {"model": name, "kwargs": kwargs})


def mismatch(error: RuntimeError) -> str:
    """A short account of ``load_state_dict``'s error: its first mismatch and how many there are."""
    kinds = ("size mismatch", "Missing", "Unexpected")
    lines = [ln.strip() for ln in str(error).splitlines() if ln.strip().startswith(kinds)]
    return f"{lines[0]}{f' (and {len(lines) - 1} more)' if len(lines) > 1 else ''}" if lines else str(error)[:300]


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
        raise CheckpointError(f"{weights}: does not fit {spec['model']} ({mismatch(e)})") from None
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


@dataclass
class Run:
    """A training run's optimiser, cosine-annealed schedule and checkpoint: built by ``open_run``,
    which resumes from ``path`` when a checkpoint of the same config is there (``start`` epochs done,
    their metrics in ``history``); ``save`` checkpoints after each epoch."""

    model: nn.Module
    opt: torch.optim.Optimizer
    sched: torch.optim.lr_scheduler.LRScheduler
    path: Path
    config_text: str
    start: int
    history: list[dict]

    def save(self) -> None:
        save_epoch(self.path, self.config_text, self.model, self.opt, self.sched, self.history)


def open_run(model: nn.Module, cfg: Any, out: Path) -> Run:
    """The optimiser (``cfg.optimizer``, ``lr``, ``weight_decay``, ``momentum``) over the trainable
    parameters, cosine annealing from ``lr`` to ``lr_min`` over ``cfg.epochs``, and ``out/checkpoint.pt``
    (resumed when present; another config's checkpoint is a ``CheckpointError``). ``cfg.device`` is
    not part of the config a checkpoint must match: a run may resume on another device."""
    opt = make_optimizer(cfg.optimizer, [p for p in model.parameters() if p.requires_grad], cfg.lr,
                         cfg.weight_decay, cfg.momentum)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=cfg.epochs, eta_min=cfg.lr_min)
    settings = {k: v for k, v in asdict(cfg).items() if k != "device"}
    path, config_text = out / "checkpoint.pt", json.dumps(settings, sort_keys=True)
    start, history = resume(path, config_text, model, opt, sched)
    return Run(model, opt, sched, path, config_text, start, history)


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
    write_text(out / "metrics.csv", "\n".join(lines) + "\n")
    write_json(out / "metrics.json", {k: v for k, v in history[-1].items() if k != "seconds"})


def _fmt(v: object) -> str:
    return f"{v:.6g}" if isinstance(v, float) and math.isfinite(v) else ("" if isinstance(v, float) else str(v))
