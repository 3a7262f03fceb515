"""The evaluation contract: metrics as docs/DESIGN.md §5 computes them, the CLI's CSVs and recordings,
resuming, and a Hydra multirun sweep."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate

from more.evaluation.metrics import EPISODE_COLUMNS, SUMMARY_COLUMNS, per_case, summarise
from more.planning.planners import TreePlanner
from more.viz import rerun_cli_env, rerun_executable
from more.world import cases
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject

ROOT = Path(__file__).resolve().parents[1]
# The entry point's evaluators are the profile's (the trained GPN, runs/train_gpn); these tests need none
ANALYTIC = ["grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic"]
BLUE = tuple(c / 255 for c in PALETTE[0])
GREY = tuple(c / 255 for c in PALETTE[5])


def _ep(case, trial, completed, actions, attempts, successes, total):
    return dict(case=case, trial=trial, seed=trial, planner="mcts", budget=10, completed=completed,
                num_actions=actions, num_pushes=actions - attempts, grasp_attempts=attempts,
                grasp_successes=successes, plan_s=total / 2, exec_s=total / 2, total_s=total)


def test_summary_equals_hand_computed_values():
    table = pd.DataFrame([
        _ep("A", 0, 1, 3, 1, 1, 10.0), _ep("A", 1, 1, 4, 2, 1, 20.0), _ep("A", 2, 0, 15, 3, 0, 30.0),
        _ep("B", 0, 1, 2, 1, 1, 4.0), _ep("B", 1, 1, 2, 1, 1, 6.0), _ep("B", 2, 1, 5, 3, 1, 8.0),
        _ep("C", 0, 0, 15, 0, 0, 50.0), _ep("C", 1, 0, 15, 0, 0, 70.0), _ep("C", 2, 0, 15, 0, 0, 90.0),
    ])
    cases_ = per_case(table)
    # A: (3 + 4 + 15) / 2 successes = 11; B: 9 / 3 = 3; C: no success -> undefined
    assert cases_.loc["A", "actions"] == 11 and cases_.loc["B", "actions"] == 3
    assert pd.isna(cases_.loc["C", "actions"])
    assert cases_.loc["A", "grasp_success"] == pytest.approx(2 / 6) and cases_.loc["B", "grasp_success"] == 0.6
    row = summarise(table).iloc[0]
    assert list(summarise(table).columns[: len(SUMMARY_COLUMNS)]) == SUMMARY_COLUMNS
    assert row["actions_per_case"] == pytest.approx((11 + 3) / 2)
    assert row["completion"] == pytest.approx((2 / 3 + 1 + 0) / 3)
    assert row["grasp_success"] == pytest.approx((2 / 6 + 3 / 5) / 2)  # C made no attempt
    assert row["time_s"] == pytest.approx((20 + 6 + 70) / 3)
    assert row["cases"] == 3 and row["trials"] == 3 and row["cases_unsolved"] == 1


def test_evaluate_config_composes_and_shrinks():
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate", overrides=["planner.budget=3", "trials=1", "cases=dir", "cases.path=/x"])
    planner = instantiate(cfg.planner)
    assert isinstance(planner, TreePlanner) and planner.search.budget == 3 and planner.search.max_depth == 4
    assert cfg.out == "runs/manual/evaluate/dir-x/mcts-3" and cfg.cases.path == "/x"  # a hand run: no DVC output


def test_evaluate_defaults_are_the_profiles():
    """No overrides: the default profile's evaluators, trials, limit, recording and episode rules (those of
    the pipeline's evaluate_* stages; tests/test_pipeline.py compares every stage); profile=tiny: tiny's."""
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("evaluate")
        tiny = compose("evaluate", overrides=["profile=tiny", "record=first"])
    for role in ("execution", "planning"):
        node = cfg.grasp[role]
        assert node._target_.endswith("GPNGrasp") and (node.post_checks, node.model_dir) == ("stable", "runs/train_gpn")
    assert (cfg.trials, cfg.limit, cfg.record, cfg.workers, cfg.episode.max_actions) == (1, 0, "none", 1, 15)
    assert (tiny.trials, tiny.limit, tiny.record, tiny.episode.max_actions) == (1, 1, "first", 5)
    assert tiny.grasp == cfg.grasp, "tiny plays the default profile's evaluators"


def _write_cases(folder: Path) -> Path:
    folder.mkdir(parents=True)
    boxed = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),
                  CaseObject("cube", GREY, (0.5, 0.0475, 0.0235), (0, 0, 0)),
                  CaseObject("cube", GREY, (0.5, -0.0475, 0.0235), (0, 0, 0)),
                  CaseObject("cube", GREY, (0.5475, 0.0, 0.0235), (0, 0, 0))))
    easy = Case((CaseObject("rect", BLUE, (0.45, 0.05, 0.0235), (0, 0, 0.3)),
                 CaseObject("cylinder", GREY, (0.6, -0.1, 0.0235), (0, 0, 0))))
    cases.save(boxed, folder / "boxed.txt")
    cases.save(easy, folder / "easy.txt")
    return folder


def _cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(rerun_cli_env(), PYTHONUNBUFFERED="1")
    return subprocess.run([sys.executable, "-m", "pipelines.evaluate", *args, *ANALYTIC], cwd=ROOT, env=env,
                          capture_output=True, text=True)


def test_cli_writes_the_contract_csvs_and_verified_recordings(tmp_path):
    folder = _write_cases(tmp_path / "cases")
    out = tmp_path / "out"
    r = _cli("planner=mcts", "planner.budget=3", "cases=dir", f"cases.path={folder}", "trials=2", "seed=0",
             "record=first", f"out={out}")
    assert r.returncode == 0, r.stderr[-2000:]
    episodes = pd.read_csv(out / "episodes.csv")
    assert list(episodes.columns[: len(EPISODE_COLUMNS)]) == EPISODE_COLUMNS and len(episodes) == 4
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.columns[: len(SUMMARY_COLUMNS)]) == SUMMARY_COLUMNS and len(summary) == 1
    assert summary.loc[0, "planner"] == "mcts" and summary.loc[0, "budget"] == 3
    assert summary.loc[0, "actions_per_case"] == pytest.approx(per_case(episodes)["actions"].mean())
    rrds = sorted(p.name for p in out.glob("*.rrd"))
    assert rrds == ["boxed-t0.rrd", "easy-t0.rrd"], "first trial of each case is recorded"
    for p in out.glob("*.rrd"):
        v = subprocess.run([str(rerun_executable()), "rrd", "verify", str(p)], env=rerun_cli_env(), capture_output=True)
        assert v.returncode == 0, v.stderr
    # resume: asking for a third trial runs only that one
    before = (out / "episodes.jsonl").read_text().splitlines()
    r = _cli("planner.budget=3", "cases=dir", f"cases.path={folder}", "trials=3", "seed=0", f"out={out}", "record=none")
    assert r.returncode == 0, r.stderr[-2000:]
    after = (out / "episodes.jsonl").read_text().splitlines()
    assert after[: len(before)] == before and len(after) == len(before) + 2
    assert len(pd.read_csv(out / "episodes.csv")) == 6
    assert sorted(json.loads(x)["trial"] for x in after[1:]) == [0, 0, 1, 1, 2, 2]  # after the stamp line


def test_cli_bad_case_folder_names_it(tmp_path):
    r = _cli("cases=dir", f"cases.path={tmp_path / 'nowhere'}", f"out={tmp_path / 'o'}")
    assert r.returncode != 0 and "nowhere" in r.stderr


def test_multirun_over_budgets(tmp_path):
    folder = tmp_path / "cases"
    folder.mkdir()
    cases.save(Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),)), folder / "lone.txt")
    base = tmp_path / "sweep"
    env_out = f"out={base}/b${{planner.budget}}"
    r = _cli("-m", "planner.budget=1,2", "cases=dir", f"cases.path={folder}", "trials=1", env_out, "record=none",
             f"hydra.sweep.dir={tmp_path / 'mr'}")
    assert r.returncode == 0, r.stderr[-2000:]
    budgets = sorted(int(pd.read_csv(base / f"b{b}" / "summary.csv").loc[0, "budget"]) for b in (1, 2))
    assert budgets == [1, 2]
    assert os.path.isdir(tmp_path / "mr" / "0") and os.path.isdir(tmp_path / "mr" / "1")
