"""The networks shipped in ``models/`` (``make demo`` plays them) are the pipeline's own: each file's
digest is the one ``dvc.lock`` records for the stage output it was copied from, so a fresh ``make
repro`` retrains exactly them; and ``dvc.lock`` holds no stage that ``dvc.yaml`` lacks."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = {  # models/<file> -> (stage, its output)
    "gpn/model.pt": ("train_gpn", "runs/train_gpn/model.pt"),
    "gpn/model.json": ("train_gpn", "runs/train_gpn/model.json"),
    "ppn/model.pt": ("train_ppn_stage2", "runs/train_ppn/stage2/model.pt"),
    "ppn/model.json": ("train_ppn_stage2", "runs/train_ppn/stage2/model.json"),
}


def lock() -> dict:
    return yaml.safe_load((ROOT / "dvc.lock").read_text())["stages"]


def test_every_network_file_is_shipped_and_nothing_else():
    found = sorted(p.relative_to(ROOT / "models").as_posix() for p in (ROOT / "models").rglob("*") if p.is_file())
    assert found == sorted([*SHIPPED, "README.md"])


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_a_shipped_network_is_the_one_dvc_lock_names(name):
    stage, path = SHIPPED[name]
    outs = {o["path"]: o["md5"] for o in lock()[stage]["outs"]}
    assert hashlib.md5((ROOT / "models" / name).read_bytes()).hexdigest() == outs[path], \
        f"models/{name} is not {stage}'s {path} of dvc.lock: copy it again after `make repro` (make models)"


def test_the_shipped_networks_load_as_the_planners_use_them():
    from more.learning.gpn.evaluator import GPNGrasp
    from more.learning.ppn.prior import PPNPrior

    assert json.loads((ROOT / "models" / "ppn" / "model.json").read_text())["model"] == "ppn_state"
    assert PPNPrior(str(ROOT / "models" / "ppn"), device="cpu").model is not None
    assert GPNGrasp(str(ROOT / "models" / "gpn"), device="cpu") is not None


def test_dvc_lock_holds_only_the_stages_of_dvc_yaml():
    env = dict(os.environ, DVC_NO_ANALYTICS="1", PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}")
    listed = subprocess.run(["dvc", "stage", "list", "--name-only"], cwd=ROOT, env=env, capture_output=True,
                            text=True, check=True).stdout.split()
    assert listed and sorted(set(lock()) - set(listed)) == [], "stale dvc.lock entries: run `make prune-lock`"
