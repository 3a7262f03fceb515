"""PPN training on a tiny real collection: loss goes down, resume and reload are exact, the split and the
agreement metric behave, stage 2 composes, and ``planner=ppn`` runs through the evaluate CLI,
executing what its prior prefers."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from hydra import compose, initialize_config_dir
from planted_priors import corner_choice
from torch import nn

from more.evaluation.collect import Collection, collect, shard_specs
from more.evaluation.episode import EpisodeConfig, TrialSetup
from more.infra.fanout import Fanout
from more.learning.checkpoint import CheckpointError, start_run
from more.learning.ppn.data import PushData
from more.learning.ppn.labels import PushGeometry
from more.learning.ppn.losses import state_loss
from more.learning.ppn.metrics import agreement, random_hit_rate
from more.learning.ppn.net import build_ppn
from more.learning.ppn.prior import PPNPrior, load_model, score_pushes
from more.learning.ppn.train import PPNTrainConfig, train
from more.planning.planners import TreePlanner
from more.search import SearchConfig
from more.viz import rerun_cli_env
from more.world.analytic_grasp import AnalyticGrasp
from more.world.cases import save
from more.world.config import SimConfig
from more.world.pushes import SamplerConfig, sample_pushes
from more.world.suites import training_suite

ROOT = Path(__file__).resolve().parents[1]
TINY_MODEL = {"width": 8, "fpn_channels": 8, "input_size": 64}


@pytest.fixture(scope="module")
def data_dir(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ppn") / "data"
    planner = TreePlanner(budget=12, search=SearchConfig(max_depth=4, early_after=4))
    collector = TrialSetup(planner, SimConfig(), AnalyticGrasp(), AnalyticGrasp(), EpisodeConfig())
    specs = shard_specs(training_suite(seed=5, n_cases=4, min_objects=5, max_objects=6), [0, 1], 1, seed=5)
    collect(Collection(out, 5), specs, collector, Fanout(), progress=False)
    return out


@pytest.fixture(scope="module")
def data(data_dir) -> PushData:
    d = PushData.load(data_dir)
    assert len(d.records) > 20 and d.records["arrangement"].nunique() == 4
    return d


def cfg(**kw) -> PPNTrainConfig:
    base = dict(model="ppn_state", model_kwargs=TINY_MODEL, epochs=1, batch_size=8, lr=1e-3, val_every=2, seed=0,
                channels_last=False)  # oneDNN aborts in some narrow channels_last backward passes (PPNTrainConfig)
    return PPNTrainConfig(**{**base, **kw})


def test_a_few_steps_reduce_the_loss(data):
    torch.manual_seed(0)
    model = build_ppn("ppn_state", **TINY_MODEL)
    groups = data.nodes(np.arange(len(data.records)))[:4]
    x, labels = data.node_batch(groups, model.input_size)
    assert x.shape == (4, 2, 64, 64) and labels.target.shape == (sum(map(len, groups)), 224, 224)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(20):
        loss = state_loss(model(x), labels, 0.8)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert losses[-1] < 0.5 * losses[0]


def test_split_is_by_arrangement_and_ratio_keeps_a_fraction(data):
    train_rows, val_rows = data.split(val_every=2)
    arr = data.records["arrangement"]
    assert set(arr.iloc[train_rows]).isdisjoint(arr.iloc[val_rows])
    assert set(arr.iloc[val_rows]) == {"train-000", "train-002"}
    half, val_again = data.split(val_every=2, data_ratio=0.5)
    assert set(arr.iloc[half]) == {"train-001"} and np.array_equal(val_again, val_rows)


def test_random_baseline_by_hand():
    assert random_hit_rate(4, 1, 1) == pytest.approx(0.25)
    assert random_hit_rate(4, 1, 3) == pytest.approx(0.75)
    assert random_hit_rate(5, 2, 3) == pytest.approx(0.9)
    assert random_hit_rate(2, 1, 3) == 1.0


class Constant(nn.Module):
    """Scores every push equally, so the ranking is the records' order (stable sort)."""

    input_size = 32
    frame = "push"

    def __init__(self) -> None:
        super().__init__()
        self.w = nn.Parameter(torch.zeros(1))

    def forward(self, x):
        return torch.zeros(len(x), 1, 320, 320) + self.w


def test_agreement_counts_roots_where_the_top_ranked_push_is_mctss_best(data):
    rows = np.arange(len(data.records))
    got = agreement(Constant(), data, rows)
    roots = [g for _, g in data.records[data.records["depth"] == 0].groupby("root") if len(g) >= 2]
    first_best = [g["label"].iloc[0] >= g["label"].max() - 1e-6 for g in roots]
    assert got["val_roots"] == len(roots) > 0
    assert got["val_top1"] == pytest.approx(np.mean(first_best))
    assert got["val_top3"] == pytest.approx(np.mean([(g["label"].iloc[:3] >= g["label"].max() - 1e-6).any()
                                                     for g in roots]))
    assert 0 < got["random_top1"] < got["random_top3"] <= 1


def test_a_training_run_uses_deterministic_algorithms(tmp_path):
    """The backward of indexing with repeated indices (the per-state PPN's read-out) accumulates in
    thread order on a CPU unless torch's deterministic algorithms are on: two runs of one config then
    drift apart (measured on the default profile's data). start_run turns them on."""
    torch.use_deterministic_algorithms(False)
    start_run(tmp_path / "run", threads=0, seed=0)
    assert torch.are_deterministic_algorithms_enabled()


def test_resume_continues_exactly_and_reload_reproduces_outputs(data, tmp_path):
    straight = train(data, tmp_path / "straight", cfg(epochs=2), progress=False)
    sliced = tmp_path / "sliced"
    train(data, sliced, cfg(epochs=2, device="cpu"), progress=False, max_epochs=1)  # a job cut after one epoch
    assert torch.load(sliced / "checkpoint.pt", weights_only=True)["epoch"] == 1
    with pytest.raises(CheckpointError, match="checkpoint"):  # other settings do not resume it ...
        train(data, sliced, cfg(epochs=2, lr=2e-3), progress=False)
    resumed = train(data, sliced, cfg(epochs=2, device="auto"), progress=False)  # ... another device does
    assert {k: v for k, v in resumed.items() if k != "seconds"} == pytest.approx(
        {k: v for k, v in straight.items() if k != "seconds"})
    a = torch.load(tmp_path / "straight" / "model.pt", weights_only=True)
    b = torch.load(sliced / "model.pt", weights_only=True)
    for k in a:  # bit for bit: training runs with deterministic algorithms (start_run)
        assert torch.equal(a[k], b[k]), k
    metrics = pd.read_csv(sliced / "metrics.csv")
    assert list(metrics["epoch"]) == [1, 2] and {"val_loss", "val_top1", "val_top3", "random_top3"} <= set(metrics)
    assert straight["val_records"] > 0 and straight["train_records"] > 0
    # reload: model.pt through load_model scores exactly as the checkpoint's weights do
    model = load_model(tmp_path / "straight", device="cpu")
    again = build_ppn("ppn_state", **TINY_MODEL)
    again.load_state_dict(torch.load(tmp_path / "straight" / "checkpoint.pt", weights_only=True)["model"])
    rows = data.records[data.records["parent"] == data.records["parent"].iloc[0]]
    pushes = [PushGeometry(int(r.r0), int(r.c0), int(r.r1), int(r.c1)) for r in rows.itertuples()]
    p = int(rows["parent"].iloc[0])
    got = score_pushes(model, data.target[p], data.objects[p], pushes)
    np.testing.assert_allclose(got, score_pushes(again.eval(), data.target[p], data.objects[p], pushes), atol=1e-6)
    assert got.shape == (len(pushes),) and (got >= 0).all() and (got <= 1.2).all()


def test_validating_only_the_last_epoch_trains_the_same_network(data, tmp_path):
    every = train(data, tmp_path / "every", cfg(epochs=3), progress=False)
    last = train(data, tmp_path / "last", cfg(epochs=3, validate_epochs=0), progress=False)
    a = torch.load(tmp_path / "every" / "model.pt", weights_only=True)
    b = torch.load(tmp_path / "last" / "model.pt", weights_only=True)
    for k in a:  # validation runs in eval mode without gradients: it moves no weight and no BN statistic
        assert torch.equal(a[k], b[k]), k
    assert {k: v for k, v in last.items() if k != "seconds"} == pytest.approx(
        {k: v for k, v in every.items() if k != "seconds"})
    rows = pd.read_csv(tmp_path / "last" / "metrics.csv")
    assert list(rows) == list(pd.read_csv(tmp_path / "every" / "metrics.csv"))  # VALIDATION_KEYS: the same columns
    assert rows["val_loss"].isna().tolist() == [True, True, False]  # left empty, not made up
    assert rows["val_top3"].isna().tolist() == [True, True, False]
    assert pd.read_csv(tmp_path / "every" / "metrics.csv")["val_loss"].notna().all()
    second = train(data, tmp_path / "second", cfg(epochs=3, validate_epochs=2), progress=False)
    assert pd.read_csv(tmp_path / "second" / "metrics.csv")["val_loss"].isna().tolist() == [True, False, False]
    assert second["val_loss"] == pytest.approx(every["val_loss"])


def test_stage_two_composes_and_starts_from_stage_one(data, tmp_path):
    with initialize_config_dir(str(ROOT / "conf"), version_base="1.3"):
        c = compose("train_ppn", overrides=["train=ppn_stage2"])
    assert (c.train.batch_size, c.train.lr, c.train.init) == (28, 1e-5, "runs/train_ppn/stage1/model.pt")
    assert c.train.beta == 0.8 and c.model.name == "ppn_state"
    one = tmp_path / "one"
    train(data, one, cfg(), progress=False)
    two = tmp_path / "two"
    out = train(data, two, cfg(init=str(one / "model.pt"), batch_size=28, lr=1e-9), progress=False)
    a = torch.load(one / "model.pt", weights_only=True)
    b = torch.load(two / "model.pt", weights_only=True)
    conv = "backbone.body.conv1.weight"
    torch.testing.assert_close(a[conv], b[conv], rtol=0, atol=1e-5)  # lr ~0: stage 2 stays at stage 1
    assert out["epoch"] == 1
    with pytest.raises(CheckpointError, match="model.pt: does not fit ppn_state"):
        train(data, tmp_path / "three", cfg(init=str(one / "model.pt"), model_kwargs={**TINY_MODEL, "width": 16}),
              progress=False)


@pytest.fixture(scope="module")
def model_dir(data_dir, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("ppn") / "model"
    train(data_dir, out, cfg(), progress=False)
    return out


def evaluate_cli(planner: str, cases_dir: Path, out: Path, *overrides: str) -> pd.DataFrame:
    """``python -m pipelines.evaluate planner=<planner>`` on the cases of ``cases_dir`` (1 trial, seed 0,
    at most 4 actions, analytic grasps; tests/ importable, for the planted priors): its episodes.csv."""
    args = [f"planner={planner}", "cases=dir", f"cases.path={cases_dir}", "trials=1", "seed=0", f"out={out}",
            "episode.max_actions=4", "grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic", *overrides]
    env = rerun_cli_env()
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "tests"), env.get("PYTHONPATH")]))
    r = subprocess.run([sys.executable, "-m", "pipelines.evaluate", *args], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    return pd.read_csv(out / "episodes.csv")


def first_push(episodes: pd.DataFrame) -> tuple[tuple[int, int], tuple[int, int]]:
    """(start, end) of the first executed action, which must be a push."""
    action = episodes.loc[0, "actions"].split(";")[0].split()
    assert action[0] == "p", episodes.loc[0, "actions"]
    return (int(action[1]), int(action[2])), (int(action[3]), int(action[4]))


@pytest.fixture(scope="module")
def cli_case(tmp_path_factory, world):
    """A training arrangement saved for the CLI (index 0: its target away from the table's sides), and the
    push candidates of its first state: the sampler's set, which the episode's generator only orders."""
    cases_dir = tmp_path_factory.mktemp("cli") / "cases"
    cases_dir.mkdir()
    (case,) = training_suite(seed=9, n_cases=1, min_objects=5, max_objects=5)
    save(case, cases_dir / f"{case.name}.txt")
    world.load(case)
    obs = world.observe()
    return cases_dir, obs, sample_pushes(obs, np.random.default_rng(0), SamplerConfig())


@pytest.mark.parametrize("planner", ["ppn", "more"])
def test_ppn_and_more_planners_run_an_episode_through_the_evaluate_cli(planner, model_dir, cli_case, tmp_path):
    """The trained PPN as the planners' prior through the CLI, and what it decides: the PPN planner
    executes the push the network scores best; run again with the network's ranking turned over
    (``planted_priors.InvertedPPN``), each planner executes another first push. MORE runs without
    widening, so it executes one of the first ``budget`` simulated pushes of its prior's ranking (it
    expands in that order): the two rankings' heads are disjoint."""
    assert PPNPrior(model_dir, device="cpu").model.input_size == 64
    cases_dir, obs, pushes = cli_case
    out = tmp_path / "eval"
    budget = 0 if planner == "ppn" else 3
    prior = [f"planner.prior.model_dir={model_dir}", "planner.prior.device=cpu"]
    more = [f"planner.budget={budget}", "planner.search.widen_below=0"] if planner == "more" else []
    episodes = evaluate_cli(planner, cases_dir, out, *prior, *more, "record=first")
    assert list(episodes["planner"]) == [planner] and episodes.loc[0, "budget"] == budget
    assert episodes.loc[0, "num_actions"] >= 1
    searched = episodes.loc[0, "simulations"]
    assert searched == 0 if planner == "ppn" else searched <= budget * 2 * episodes.loc[0, "decisions"]
    assert (out / "train-000-t0.rrd").is_file()

    inverted = evaluate_cli(planner, cases_dir, tmp_path / "inverted", *prior, *more, "record=none",
                            "planner.prior._target_=planted_priors.InvertedPPN")
    values = dict(zip(((p.start, p.end) for p in pushes), PPNPrior(model_dir, device="cpu").score(obs, pushes),
                      strict=True))
    ours, theirs = first_push(episodes), first_push(inverted)
    assert ours in values and theirs in values, "the first push is a candidate of the first state"
    assert ours != theirs, f"the prior turned over, {planner} still executes {ours}"
    if planner == "ppn":  # the best-scored push (the target is away from the sides: no check drops it)
        assert values[ours] == pytest.approx(max(values.values()), abs=1e-6), (values[ours], max(values.values()))
        assert values[theirs] == pytest.approx(min(values.values()), abs=1e-6), (values[theirs], min(values.values()))


@pytest.mark.parametrize("planner", ["ppn", "more"])
def test_the_planners_execute_the_push_a_planted_prior_prefers(planner, cli_case, tmp_path):
    """A prior that gives 1.2 to one push, the one starting nearest a corner of the image, and 0 to
    every other (``planted_priors.CornerPrior``): the PPN planner executes that push (its best-scored;
    no check drops it), and so does MORE-3, widening and all: it expands in the prior's order, no
    other root action's prior (0) reaches the first child's Q_guide (> 0), so that child is the only
    push it simulates at the root, and it executes a simulated push. Two corners, two first pushes. No
    model folder (the prior has none), so the run needs no trained network on disk (a fresh clone)."""
    cases_dir, _, pushes = cli_case
    wanted = {corner: pushes[corner_choice(pushes, corner)] for corner in ((0, 0), (223, 223))}
    assert len({(p.start, p.end) for p in wanted.values()}) == 2
    budget = ["planner.budget=3"] if planner == "more" else []
    for (row, col), push in wanted.items():
        episodes = evaluate_cli(planner, cases_dir, tmp_path / f"corner-{row}", "record=none", *budget,
                                "planner.prior._target_=planted_priors.CornerPrior", "planner.prior.model_dir=null",
                                f"+planner.prior.corner=[{row},{col}]")
        assert first_push(episodes) == (push.start, push.end), f"corner ({row}, {col})"


def test_label_figure_is_drawn_from_a_dataset(data_dir, tmp_path):
    from reports.fig_ppn_labels import draw  # noqa: PLC0415

    out = draw(data_dir, tmp_path / "labels.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 10_000
