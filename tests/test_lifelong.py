"""The lifelong loop on a real tiny round: MCTS data and a PPN trained a few steps on it (round 0),
then MORE-2 with that PPN collects a new arrangement's trees, the PPN fine-tunes on the union, MORE-2
with the new PPN plays one hard case; the rounds table; the CLI run again does no work. Plus the
round chaining, the per-round arrangements and the union of dataset folders without simulation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir

from more.evaluation import lifelong
from more.evaluation.collect import Collection, collect, shard_specs
from more.evaluation.episode import EpisodeConfig, TrialSetup
from more.evaluation.lifelong import COLUMNS, chain, round_arrangements, run_round
from more.infra.fanout import Fanout
from more.learning.datasets import DatasetError
from more.learning.ppn.data import PushData
from more.learning.ppn.prior import load_model
from more.learning.ppn.store import shard_paths
from more.learning.ppn.train import PPNTrainConfig, train
from more.planning.planners import TreePlanner
from more.search import SearchConfig
from more.world.analytic_grasp import AnalyticGrasp
from more.world.config import SimConfig
from more.world.suites import training_suite
from pipelines.lifelong import for_round, round_zero, work_of

ROOT = Path(__file__).resolve().parents[1]
TINY_MODEL = {"width": 8, "fpn_channels": 8, "input_size": 64}


@pytest.fixture(scope="module")
def round0(tmp_path_factory) -> dict:
    """Round 0 in miniature: MCTS-8 trees of 3 arrangements x 2 switches, a PPN trained one epoch."""
    root = tmp_path_factory.mktemp("lifelong")
    data = root / "push_data"
    planner = TreePlanner(budget=8, search=SearchConfig(max_depth=4, early_after=4))
    collector = TrialSetup(planner, SimConfig(), AnalyticGrasp(), AnalyticGrasp(), EpisodeConfig())
    specs = shard_specs(training_suite(seed=1, n_cases=3, min_objects=5, max_objects=6), [0, 1], 1, seed=0)
    collect(Collection(data, 0, stats=root / "push_data.stats.json"), specs, collector, Fanout(), progress=False)
    ppn = root / "stage2"
    train(data, ppn, PPNTrainConfig(model="ppn_state", model_kwargs=TINY_MODEL, epochs=1, lr=1e-3, val_every=2),
          progress=False)
    return {"root": root, "data": data, "ppn": ppn}


def overrides(r0: dict) -> list[str]:
    root = r0["root"]
    return [f"root={root / 'lifelong'}", "round=1", f"prev={r0['ppn']}", f"data=[{r0['data']}]",
            "collect.base=3", "collect.arrangements=1", "collect.switches=[0,1]", "collect.planner.budget=2",
            "collect.workers=1", "train.epochs=1", "train.batch_size=8", "evaluate.planner.budget=2",
            "train.channels_last=false",  # oneDNN aborts in some narrow channels_last backward passes (PPNTrainConfig)
            "evaluate.limit=1", f"evaluate.cases.folder={root / 'cases'}", f"round0.data={r0['data']}",
            f"round0.train=[{r0['ppn']}]", f"round0.eval={root / 'no-eval'}",
            "grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic"]


def rounds_of(cfg):
    return lifelong.rounds(cfg.prev, list(cfg.data), cfg.root, int(cfg.rounds), int(cfg.round), cfg.out)


def compose_lifelong(args: list[str]):
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose("lifelong", overrides=args)


@pytest.fixture(scope="module")
def round1(round0) -> dict:
    cfg = compose_lifelong(overrides(round0))
    (r,) = rounds_of(cfg)
    state = run_round(r, work_of(for_round(cfg, r), r), progress=False)
    return {"cfg": cfg, "round": r, "state": state}


def test_a_round_extends_the_data_fine_tunes_and_evaluates(round0, round1):
    r, state = round1["round"], round1["state"]
    assert r.out == round0["root"] / "lifelong" / "round-1" and r.union == [round0["data"], r.data_dir]
    assert state["work"] == {"shards": 2, "trained": True, "trials": 1}
    # the round's dataset: new shards of the round's own (new) arrangement, played by MORE-2
    old, new = shard_paths(round0["data"]), shard_paths(r.data_dir)
    assert len(new) == 2 and {p.name for p in new} == {"train-003-s0-t0", "train-003-s1-t0"}
    assert not {p.name for p in old} & {p.name for p in new}
    assert state["collect"]["planner"] == "MORE-2" and state["collect"]["arrangements"] == 1
    union = PushData.load(r.union)
    m0, m1 = (json.loads((d / "manifest.json").read_text()) for d in (round0["data"], r.data_dir))
    assert m1["records"] > 0 and len(union.records) == m0["records"] + m1["records"]
    with_records = sum(s["records"] > 0 for m in (m0, m1) for s in m["per_shard"].values())
    assert union.records["shard"].nunique() == with_records  # shards of both folders, none merged
    assert state["train"]["union_records"] == m0["records"] + m1["records"]
    # a fine-tuned PPN that loads and differs from the previous one
    before, after = load_model(round0["ppn"], "cpu"), load_model(r.ppn_dir, "cpu")
    diff = [not torch.equal(a, b) for a, b in zip(before.state_dict().values(), after.state_dict().values(),
                                                    strict=True)]
    assert any(diff)
    assert json.loads((r.ppn_dir / "model.json").read_text()) == json.loads((round0["ppn"] / "model.json").read_text())
    assert (r.ppn_dir / "metrics.json").is_file()
    # MORE-2 with the new PPN on the first hard case
    eps = pd.read_csv(r.eval_dir / "episodes.csv")
    assert list(eps["case"]) == ["adv-000"] and set(eps["planner"]) == {"more"} and set(eps["budget"]) == {2}
    assert (r.eval_dir / "summary.csv").is_file() and (r.eval_dir / "summary.json").is_file()
    assert state["summary"]["cases"] == 1 and state["collect_s"] > 0 and state["train"]["wall_s"] > 0


def test_rounds_table_has_round_0_and_the_round(round0, round1):
    cfg = round1["cfg"]
    table = lifelong.table(round_zero(cfg), [round1["round"].out], int(cfg.evaluate.trials))
    assert list(table.columns[:len(COLUMNS)]) == COLUMNS and list(table["round"]) == [0, 1]
    r0, r1 = table.iloc[0], table.iloc[1]
    assert (r0["planner_collect"], r1["planner_collect"]) == ("MCTS-8", "MORE-2")
    assert (r0["arrangements"], r1["arrangements"]) == (3, 1)
    assert r0["total_transitions"] == r0["new_transitions"]
    assert r1["total_transitions"] == r0["new_transitions"] + r1["new_transitions"]
    assert r0["collect_s"] > 0 and r1["collect_s"] > 0 and r0["train_s"] > 0 and r1["train_s"] > 0
    assert pd.isna(r0["actions_per_case"]) and r1["cases"] == 1 and r1["eval"] == "MORE-2"  # no round-0 eval here
    assert r1["time_s"] == pytest.approx(round1["state"]["summary"]["time_s"])


def test_the_cli_resumes_a_finished_round_without_work(round0, round1):
    r = round1["round"]
    stamp = {p: p.stat().st_mtime_ns for p in (r.ppn_dir / "model.pt", r.ppn_dir / "checkpoint.pt")}
    shards = [p.name for p in shard_paths(r.data_dir)]
    log = (r.eval_dir / "episodes.jsonl").read_text()
    res = subprocess.run([sys.executable, "-m", "pipelines.lifelong", *overrides(round0)], cwd=ROOT,
                         capture_output=True, text=True, timeout=300, env={**os.environ, "CI": "1"})
    assert res.returncode == 0, res.stderr[-3000:]
    assert "this run: 0 shards collected, fine-tune already done, 0 trials evaluated" in res.stdout
    assert "round 1: MORE-2 collected 2 shards" in res.stdout and "actions per case" in res.stdout
    assert "s per case" in res.stdout and "MCTS-8" in res.stdout  # the table after the round, round 0 first
    assert {p: p.stat().st_mtime_ns for p in stamp} == stamp
    assert [p.name for p in shard_paths(r.data_dir)] == shards and (r.eval_dir / "episodes.jsonl").read_text() == log


def test_rounds_chain_from_round_0(tmp_path):
    rounds = chain("runs/train_ppn/stage2", ["runs/push_data"], tmp_path, 3)
    assert [r.index for r in rounds] == [1, 2, 3]
    assert rounds[0].prev == Path("runs/train_ppn/stage2") and rounds[0].data == (Path("runs/push_data"),)
    assert rounds[2].prev == tmp_path / "round-2" / "ppn"
    assert rounds[2].union == [Path("runs/push_data"), tmp_path / "round-1" / "data", tmp_path / "round-2" / "data",
                               tmp_path / "round-3" / "data"]
    cfg = compose_lifelong([f"root={tmp_path}", "rounds=2"])
    assert [r.out for r in rounds_of(cfg)] == [tmp_path / "round-1", tmp_path / "round-2"]


def test_each_round_plays_new_arrangements():
    def make(n):
        return training_suite(seed=1, n_cases=n, min_objects=5, max_objects=6)

    r1, r2 = (round_arrangements(make, 4, 2, k) for k in (1, 2))
    assert [c.name for c in r1] == ["train-004", "train-005"] and [c.name for c in r2] == ["train-006", "train-007"]
    assert [c.objects for c in r1] == [c.objects for c in make(6)[4:6]]  # the generator continued, not reseeded
    with pytest.raises(ValueError):
        round_arrangements(make, 4, 2, 0)


def test_a_dataset_folder_named_twice_is_refused(round0):
    with pytest.raises(DatasetError, match="named twice"):
        PushData.load([round0["data"], round0["data"]])
    assert PushData.load([round0["data"]]).records["shard"].iloc[0].startswith("train-")  # one folder: plain names
