"""The demo entry point end to end: Hydra composition, a recorded episode, determinism (the whole
pipeline's `dvc exp run` is in test_pipeline.py)."""

from __future__ import annotations

import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import yaml
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf

from more.viz import rerun_cli_env, rerun_executable
from more.world.config import SimConfig

ROOT = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
# The demo's evaluators are the profile's (the trained GPN, runs/train_gpn); these tests need none
ANALYTIC = ["grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic"]


def env() -> dict[str, str]:
    e = rerun_cli_env()
    e.update(DVC_NO_ANALYTICS="1", PATH=f"{BIN}{os.pathsep}{e.get('PATH', '')}")
    return e


def test_config_composes_into_the_library_objects():
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("demo", overrides=["sim.push_speed=0.15", "episode.max_actions=2", "planner.budget=4",
                                         *ANALYTIC])
        default = compose("demo")
    sim = instantiate(cfg.sim)
    assert isinstance(sim, SimConfig) and sim.push_speed == 0.15
    assert sim == SimConfig(push_speed=0.15)  # the yaml mirrors the dataclass defaults
    assert instantiate(cfg.grasp.execution).config.centre_radius == 2.0
    assert cfg.grasp.planning == cfg.grasp.execution
    assert instantiate(cfg.planner).search.budget == 4 and instantiate(cfg.episode).max_actions == 2
    # the defaults: the profile's (the demo@* stages', test_a_hand_run_demo_composes_what_its_stage_runs),
    # written where no DVC stage writes
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    assert default.planner.budget == default.demo.budget == params["demo"]["budget"]
    assert default.out == "runs/manual/demo/mcts" and default.record is True


def demo_stages() -> dict[str, list[str]]:
    """The demo@* stages' commands as DVC renders dvc.yaml with params.yaml (the default profile)."""
    from dvc.repo import Repo  # noqa: PLC0415

    with Repo(str(ROOT)) as repo:
        return {s.addressing: s.cmd if isinstance(s.cmd, list) else [s.cmd] for s in repo.index.stages
                if s.addressing.startswith("demo@")}


@pytest.mark.parametrize("planner", ["mcts", "more"])
def test_a_hand_run_demo_composes_what_its_stage_runs(planner):
    """`python -m pipelines.demo planner=<p>` by hand composes the demo@<p> stage's settings (its
    evaluators, episode rules, budget, seed, device: params.yaml's), all but where it writes."""
    (cmd,) = demo_stages()[f"demo@{planner}"]
    argv = shlex.split(cmd)
    assert argv[:3] == ["python", "-m", "pipelines.demo"]
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    for role in ("execution", "planning"):  # the stage names params' evaluators
        assert f"grasp@grasp.{role}={params['grasp'][role]}" in argv[3:], argv
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        stage = OmegaConf.to_container(compose("demo", overrides=argv[3:]), resolve=True)
        hand = OmegaConf.to_container(compose("demo", overrides=[f"planner={planner}"]), resolve=True)
        named = {role: OmegaConf.to_container(compose("demo", overrides=[f"grasp@grasp.{role}={name}"]).grasp[role],
                                              resolve=True) for role, name in params["grasp"].items()}
    assert (stage["out"], hand["out"]) == (f"runs/demo/{planner}", f"runs/manual/demo/{planner}")
    assert {**hand, "out": None} == {**stage, "out": None}
    assert hand["grasp"] == named and hand["planner"]["name"] == planner
    assert hand["episode"]["max_actions"] == params["episode"]["max_actions"]


def run_demo(out: Path, *overrides: str) -> dict:
    subprocess.run([sys.executable, "-m", "pipelines.demo", f"out={out}", *ANALYTIC, *overrides], cwd=ROOT,
                   env=env(), check=True, capture_output=True, text=True)
    return json.loads((out / "result.json").read_text())


def test_demo_writes_a_verified_recording_and_is_deterministic(tmp_path):
    a = run_demo(tmp_path / "a", "seed=3", "planner.budget=3")
    b = run_demo(tmp_path / "b", "seed=3", "planner.budget=3")
    assert a["num_actions"] >= 1 and a["num_pushes"] + a["grasp_attempts"] == a["num_actions"]
    timing = {"plan_s", "exec_s", "total_s"}
    assert {k: v for k, v in a.items() if k not in timing} == {k: v for k, v in b.items() if k not in timing}
    assert (tmp_path / "a" / f"{a['case']}.txt").read_text() == (tmp_path / "b" / f"{b['case']}.txt").read_text()
    rrd = tmp_path / "a" / "episode-000.rrd"
    verify = subprocess.run([str(rerun_executable()), "rrd", "verify", str(rrd)], env=env(), capture_output=True)
    assert verify.returncode == 0, verify.stderr


def test_demo_with_recording_off_writes_no_rrd(tmp_path):
    run_demo(tmp_path, "record=false", "episode.max_actions=1", "planner.budget=2")
    assert not list(tmp_path.glob("*.rrd"))


@pytest.mark.e2e
def test_make_demo_plays_the_shipped_networks_and_reports(tmp_path):
    """``make demo`` as the README runs it, on one case: two recordings, the three evaluations with
    models/'s networks (nothing trained), the short report with the paper's rows and what to do next."""
    out = tmp_path / "first"
    r = subprocess.run(["make", "demo", "CORE=", f"PY={sys.executable}", f"DEMO={out}", "DEMO_CASES=1"], cwd=ROOT,
                       env=env(), capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    for planner in ("more", "mcts"):
        rrd = out / "demo" / planner / "episode-000.rrd"
        assert rrd.stat().st_size > 10_000, rrd
        verify = subprocess.run([str(rerun_executable()), "rrd", "verify", str(rrd)], env=env(), capture_output=True)
        assert verify.returncode == 0, verify.stderr
    for run in ("more-10", "mcts-10", "ppn-0"):
        config = yaml.safe_load((out / "hard" / run / ".hydra-run" / ".hydra" / "config.yaml").read_text())
        assert config["grasp"]["execution"]["model_dir"] == config["grasp"]["planning"]["model_dir"] == "models/gpn"
        assert run == "mcts-10" or config["planner"]["prior"]["model_dir"] == "models/ppn"
        assert len(json.loads((out / "hard" / run / "summary.json").read_text())) > 0
    report = (out / "REPORT.md").read_text()
    assert report in r.stdout, "the report is printed at the end"
    for row in ("| ours | MORE-10 |", "| ours | MCTS-10 |", "| ours | PPN |",
                "| paper | MORE-10 (ablation text) | 2.80", "| paper | PPN (Table I) | 3.68"):
        assert row in report, row
    assert f"make view RRD={out.as_posix()}/demo/more/episode-000.rrd" in report and "make repro" in report
