"""Results you can trust: an evaluation rerun into the same folder never returns a row of a run with
other settings, inputs or code (``more.infra.resume``, the stamp of ``pipelines.compose.run_stamp``),
and a killed run resumed under the same stamp ends as an uninterrupted one."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir

from more.evaluation.trials import RunLog, TrialPlan, evaluate
from more.infra import stamp as stamps
from more.infra.resume import ResumeError, open_log
from more.learning.checkpoint import save_trained
from more.learning.gpn.net import build_gpn
from more.learning.ppn.net import build_ppn
from more.world import cases
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from pipelines.compose import case_suite, run_stamp
from pipelines.play import trial_setup

ROOT = Path(__file__).resolve().parents[1]
BLUE = tuple(c / 255 for c in PALETTE[0])
GREY = tuple(c / 255 for c in PALETTE[5])
TIME = ["plan_s", "exec_s", "total_s"]
TINY_PPN = {"width": 8, "fpn_channels": 8, "input_size": 64}


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> Path:
    """Two small cases: a boxed-in cube (needs a push) and a loose one."""
    out = tmp_path_factory.mktemp("cases")
    cases.save(Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),
                     CaseObject("cube", GREY, (0.5, 0.0475, 0.0235), (0, 0, 0)),
                     CaseObject("cube", GREY, (0.5, -0.0475, 0.0235), (0, 0, 0)))), out / "boxed.txt")
    cases.save(Case((CaseObject("rect", BLUE, (0.45, 0.05, 0.0235), (0, 0, 0.3)),)), out / "loose.txt")
    return out


def model_dir(path: Path, build, name: str, seed: int, **kwargs) -> Path:
    torch.manual_seed(seed)
    path.mkdir(parents=True, exist_ok=True)
    save_trained(path, build(name, **kwargs), name, kwargs)
    return path


def run(folder: Path, out: Path, *overrides: str, resume: bool = True) -> pd.DataFrame:
    """One evaluation through the composed config, as ``pipelines.evaluate`` runs it."""
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=["planner.budget=2", "cases=dir", f"cases.path={folder}", "trials=1",
                                             "episode.max_actions=3", "record=none", f"out={out}",
                                             "grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic",
                                             *overrides])
    suite = case_suite(cfg.cases)
    return evaluate(suite, trial_setup(cfg), TrialPlan(1, 0, "none"), RunLog(out, run_stamp(cfg, suite), resume))


def rows_of(out: Path) -> list[dict]:
    return [json.loads(line) for line in (out / "episodes.jsonl").read_text().splitlines()[1:]]


@pytest.fixture(scope="module")
def models(tmp_path_factory) -> dict[str, Path]:
    root = tmp_path_factory.mktemp("models")
    return {"ppn": model_dir(root / "ppn", build_ppn, "ppn_state", 0, **TINY_PPN),
            "gpn": model_dir(root / "gpn", build_gpn, "gpn_fast", 0)}


def changes(models: dict[str, Path]) -> dict[str, tuple[list[str], list[str], str]]:
    """The five settings the issue names: (base overrides, changed overrides, the stamp key that differs)."""
    more = ["planner=more", f"planner.prior.model_dir={models['ppn']}", "planner.prior.device=cpu"]
    return {
        "max_actions": ([], ["episode.max_actions=2"], "config.episode.max_actions: 3 -> 2"),
        "sim": ([], ["sim.push_speed=0.15"], "config.sim.push_speed: 0.2 -> 0.15"),
        "grasp evaluator": ([], ["grasp@grasp.execution=gpn_checked", f"grasp.execution.model_dir={models['gpn']}",
                                 "grasp.execution.device=cpu"], "config.grasp.execution._target_"),
        "ppn model": (more, more, "inputs.planner.prior.model_dir"),
    }


@pytest.mark.parametrize("what", ["max_actions", "sim", "grasp evaluator", "ppn model"])
def test_a_changed_setting_never_reuses_a_row(what, folder, models, tmp_path):
    base, changed, key = changes(models)[what]
    out = tmp_path / "out"
    run(folder, out, *base)
    first = rows_of(out)
    assert len(first) == 2
    if what == "ppn model":  # the same folder, other weights: only the digest of model.pt can tell
        model_dir(models["ppn"].parent / "ppn", build_ppn, "ppn_state", 1, **TINY_PPN)
    with pytest.raises(ResumeError) as e:
        run(folder, out, *changed)
    message = str(e.value)
    assert str(out) in message and key in message and "Not a single row of it is reused" in message
    assert rows_of(out) == first, "the refused run wrote nothing"
    fresh = run(folder, out, *changed, resume=False)
    assert len(rows_of(out)) == 2 and len(fresh) == 2, "played afresh: only this run's rows"
    aside = [p for p in out.glob("episodes.*.jsonl")]
    assert len(aside) == 1 and [json.loads(x) for x in aside[0].read_text().splitlines()[1:]] == first
    if what == "ppn model":
        model_dir(models["ppn"], build_ppn, "ppn_state", 0, **TINY_PPN)  # back for the other tests


def test_an_edit_of_the_code_changes_the_version_and_refuses_the_log(folder, tmp_path, monkeypatch):
    copy = tmp_path / "project"
    shutil.copytree(ROOT / "more", copy / "more", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "pipelines", copy / "pipelines", ignore=shutil.ignore_patterns("__pycache__"))
    before = stamps.code_version.__wrapped__(copy)
    with open(copy / "more" / "search" / "rules.py", "a") as f:
        f.write("\n# an edit\n")
    assert stamps.code_version.__wrapped__(copy) != before
    out = tmp_path / "out"
    run(folder, out)
    monkeypatch.setattr(stamps, "code_version", lambda: "edited-code")
    with pytest.raises(ResumeError, match=r"code: '[0-9a-f]{12}' -> 'edited-code'"):
        run(folder, out)


def test_a_log_without_a_stamp_is_refused(tmp_path):
    log = tmp_path / "episodes.jsonl"
    log.write_text(json.dumps({"case": "a", "trial": 0, "seed": 1}) + "\n")
    with pytest.raises(ResumeError, match="without a stamp"):
        open_log(log, {"config": {}})
    with open_log(log, {"config": {}}, resume=False) as fresh:
        assert fresh.rows == []
    assert (tmp_path / "episodes.unstamped.jsonl").is_file()


def test_resume_after_sigkill_gives_the_rows_of_an_uninterrupted_run(folder, tmp_path):
    args = ["planner=mcts", "planner.budget=3", "cases=dir", f"cases.path={folder}", "trials=3", "seed=0",
            "record=none", "grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic"]
    env = {**os.environ, "CI": "1", "PYTHONUNBUFFERED": "1"}
    whole = tmp_path / "whole"
    r = subprocess.run([sys.executable, "-m", "pipelines.evaluate", *args, f"out={whole}"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    cut = tmp_path / "cut"
    proc = subprocess.Popen([sys.executable, "-m", "pipelines.evaluate", *args, f"out={cut}"], cwd=ROOT, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = cut / "episodes.jsonl"
    for _ in range(6000):  # until two trials are logged (steps of 0.05 s, bounded)
        if log.is_file() and len(log.read_text().splitlines()) >= 3:
            break
        if proc.poll() is not None:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    kept = len(log.read_text().splitlines()) - 1
    assert 2 <= kept < 6, "killed part-way"
    r = subprocess.run([sys.executable, "-m", "pipelines.evaluate", *args, f"out={cut}"], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    a = pd.read_csv(whole / "episodes.csv").drop(columns=TIME)
    b = pd.read_csv(cut / "episodes.csv").drop(columns=TIME)
    pd.testing.assert_frame_equal(a, b)
    assert len(log.read_text().splitlines()) == 1 + 6, "the resumed run played only the missing trials"
