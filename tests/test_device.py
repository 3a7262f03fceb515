"""Where the work runs, from one place: ``device`` (both trainings, every network query), ``executor``,
``ray_address`` and the worker counts are pipeline parameters, so `dvc exp run -S profile=paper -S
device=cuda` reaches every stage; the device setting resolves (or fails clearly) on this CPU machine."""

from __future__ import annotations

import shlex
import shutil
from pathlib import Path

import pytest
import torch
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf

from more.learning.checkpoint import DeviceError, resolve_device
from pipelines.params import compose_params

ROOT = Path(__file__).resolve().parents[1]
CONFIG_OF = {"pipelines.ablate": "ablate", "reports.build": "report", "pipelines.lifelong_rounds": "lifelong"}
NETWORK_STAGES = ("train_gpn", "gpn_eval", "collect_push", "train_ppn_stage1", "train_ppn_stage2", "evaluate_",
                  "ablate_", "lifelong@", "real_eval@", "demo@")


def test_auto_is_the_cpu_here_and_cuda_when_torch_sees_one(monkeypatch):
    if not torch.cuda.is_available():
        assert resolve_device("auto") == torch.device("cpu")
        with pytest.raises(DeviceError, match="no usable CUDA device.*TORCH_INDEX"):
            resolve_device("cuda")
    monkeypatch.setattr(torch.cuda, "is_available", lambda: True)
    assert resolve_device("auto") == torch.device("cuda") and resolve_device("cuda:1") == torch.device("cuda", 1)
    assert resolve_device("cpu") == torch.device("cpu")
    with pytest.raises(DeviceError, match="'gpu'.*not a device"):
        resolve_device("gpu")


def _rendered_stages(tmp_path: Path, overrides: list[str]) -> dict[str, list[str]]:
    """The stage commands DVC renders from params.yaml composed with ``overrides`` (what `dvc exp run
    -S ...` does), in a scratch DVC project holding this dvc.yaml."""
    from dvc.repo import Repo  # noqa: PLC0415

    shutil.copy(ROOT / "dvc.yaml", tmp_path / "dvc.yaml")
    (tmp_path / "params.yaml").write_text(compose_params(overrides))
    Repo.init(str(tmp_path), no_scm=True).close()
    with Repo(str(tmp_path)) as repo:
        return {s.name: s.cmd if isinstance(s.cmd, list) else [s.cmd] for s in repo.index.stages}


def _compose(cmd: str):
    argv = shlex.split(cmd)
    if argv[:2] != ["python", "-m"]:
        return None
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose(CONFIG_OF.get(argv[2], argv[2].split(".")[1]), overrides=argv[3:])
    return OmegaConf.create(OmegaConf.to_container(cfg, resolve=True))


def _devices(cfg) -> list[str]:
    """Every ``device`` value in a composed config, at any depth."""
    found = []

    def walk(node):
        if isinstance(node, dict):
            found.extend(str(v) for k, v in node.items() if k == "device")
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)
    walk(OmegaConf.to_container(cfg))
    return found


def test_paper_profile_on_cuda_through_params_reaches_every_stage(tmp_path):
    stages = _rendered_stages(tmp_path, ["profile=paper", "device=cuda", "executor=ray",
                                         "ray_address=ray://head:10001", "collect_push.workers=32",
                                         "evaluate.workers=4"])
    seen = set()
    for name, cmds in stages.items():
        for cmd in cmds:
            cfg = _compose(cmd)
            if cfg is None or not name.startswith(NETWORK_STAGES):
                continue
            seen.add(name.split("@")[0])
            devices = _devices(cfg)
            assert devices and set(devices) == {"cuda"}, (name, devices)
            if name.startswith(("train_", "ablate_train")):
                assert cfg.train.device == "cuda"
            if name.startswith("train_ppn"):
                assert cfg.model.name == "ppn_paper"  # the paper's network, trained on the GPU
            if name == "collect_push" or name.startswith("evaluate_"):
                assert cfg.executor == "ray" and cfg.ray.address == "ray://head:10001"
                assert cfg.workers == (32 if name == "collect_push" else 4)
            if name.startswith("lifelong@"):
                assert cfg.collect.executor == "ray" and cfg.ray.address == "ray://head:10001"
    assert seen >= {"train_gpn", "gpn_eval", "collect_push", "train_ppn_stage1", "train_ppn_stage2", "evaluate_mcts",
                    "evaluate_more", "evaluate_ppn", "ablate_train", "ablate_more", "lifelong", "real_eval", "demo"}


def test_default_params_run_locally_on_auto(tmp_path):
    stages = _rendered_stages(tmp_path, [])
    cfg = _compose(stages["collect_push"][0])
    assert (cfg.executor, cfg.ray.address, cfg.workers, cfg.device) == ("local", "local", 2, "auto")
    ray = instantiate({"_target_": "more.infra.fanout.RayConfig.of", "value": OmegaConf.to_container(cfg.ray)})
    assert ray.address is None  # `local` is the DVC-friendly spelling of "start an instance for this run"
    cfg = _compose(stages["evaluate_more@hard-10"][0])
    assert (cfg.workers, cfg.planner.prior.device, cfg.device) == (1, "auto", "auto")
