"""GPN training end to end on tiny real data: loss falls, checkpoints reload to identical outputs,
a killed run resumes, corrupt files are named, and the trained evaluator plugs into an episode."""

from __future__ import annotations

import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
from conftest import grasp_data

from more.learning.checkpoint import CheckpointError, load_checkpoint
from more.learning.gpn.data import CollectConfig, collect, drop_scene
from more.learning.gpn.evaluator import GPNGrasp
from more.learning.gpn.train import TrainConfig, train

ROOT = Path(__file__).resolve().parents[1]
# width 8 crashes in oneDNN's channels_last backward on this CPU (torch 2.13): 16 is the smallest used
SMALL = {"width": 16, "fpn_channels": 32}


@pytest.fixture(scope="module")
def data(tmp_path_factory, world):
    return grasp_data(tmp_path_factory, world, "grasp-data", scenes=8, seed=2, trials=8)


def test_tipped_drops_leave_some_blocks_off_their_base(world):
    flat = CollectConfig(objects=6)
    assert all(o.euler[:2] == (0.0, 0.0) for o in drop_scene(3, 7, flat).objects)
    # the share drawn only when asked for: the untipped scenes (and the data made from them) stay as they were
    assert drop_scene(3, 7, flat) == drop_scene(3, 7, CollectConfig(objects=6, tipped=0.0))
    tipped = drop_scene(3, 7, CollectConfig(objects=6, tipped=1.0))
    assert all(o.euler[:2] != (0.0, 0.0) for o in tipped.objects)
    world.load(tipped)
    world.settle()
    ups = np.array([b.rotation[2, 2] for b in world.placed_blocks()])  # the block's own z seen from world z
    assert (np.abs(ups) < 0.5).any(), ups  # at least one settled on a side face
    assert not world.blown_up() and not world.outside()


def cfg(**kw) -> TrainConfig:
    base = dict(model="gpn_fast", model_kwargs=SMALL, epochs=6, batch_size=4, lr=3e-3, val_every=4, seed=0)
    return TrainConfig(**{**base, **kw})


def test_training_reduces_loss_and_reloads_identically(data, tmp_path, world):
    final = train(data, tmp_path, cfg(), progress=False)
    rows = (tmp_path / "metrics.csv").read_text().splitlines()
    header, first, last = rows[0].split(","), rows[1].split(","), rows[-1].split(",")
    loss = header.index("train_loss")
    assert len(rows) == 7 and float(last[loss]) < float(first[loss])
    assert json.loads((tmp_path / "metrics.json").read_text())["epoch"] == 6 == final["epoch"]
    for key in ("val_loss", "val_auc", "val_precision_08"):
        assert key in final
    from more.learning.gpn.data import drop_scene

    world.load(drop_scene(99, 5, CollectConfig(objects=6)))
    obs = world.observe()
    a, b = GPNGrasp(str(tmp_path)), GPNGrasp(str(tmp_path))
    np.testing.assert_array_equal(a.scores(obs), b.scores(obs))
    est = a.evaluate(obs)
    assert obs.seg[est.row, est.col] == obs.target_label and 0 <= est.angle_index < 16


def test_validating_every_third_epoch_trains_the_same_network(data, tmp_path):
    every = train(data, tmp_path / "every", cfg(epochs=4), progress=False)
    third = train(data, tmp_path / "third", cfg(epochs=4, validate_epochs=3), progress=False)
    a, b = (load_checkpoint(tmp_path / d / "model.pt") for d in ("every", "third"))
    for k in a:  # validation runs in eval mode without gradients: it moves no weight and no BN statistic
        assert torch.equal(a[k], b[k]), k
    assert {k: v for k, v in third.items() if k != "seconds"} == pytest.approx(
        {k: v for k, v in every.items() if k != "seconds"})
    rows, all_rows = pd.read_csv(tmp_path / "third" / "metrics.csv"), pd.read_csv(tmp_path / "every" / "metrics.csv")
    assert list(rows) == list(all_rows)  # VALIDATION_KEYS: the same columns, left empty, not made up
    assert rows["val_auc"].isna().tolist() == [True, True, False, False]
    assert all_rows["val_auc"].notna().all()
    assert rows["val_loss"].iloc[2] == pytest.approx(all_rows["val_loss"].iloc[2])


@pytest.mark.slow  # two 40-epoch trainings, one killed: ~1.5 min
def test_killed_training_resumes_from_its_checkpoint(data, tmp_path):
    code = ("import sys; from more.learning.gpn.train import TrainConfig, train; "
            f"train(sys.argv[1], sys.argv[2], TrainConfig(model='gpn_fast', model_kwargs={SMALL!r}, epochs=40, "
            "batch_size=4, lr=3e-3, val_every=4), progress=False)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(data), str(tmp_path)], cwd=ROOT)
    deadline = time.monotonic() + 120
    ckpt = tmp_path / "checkpoint.pt"
    while time.monotonic() < deadline and not (ckpt.exists() and load_checkpoint(ckpt)["epoch"] >= 2):
        time.sleep(0.1)
    proc.kill()
    proc.wait()
    done = load_checkpoint(ckpt)["epoch"]
    assert 2 <= done < 40 and not (tmp_path / "model.pt").exists()
    before = (tmp_path / "metrics.csv").read_text().splitlines()
    final = train(data, tmp_path, TrainConfig(model="gpn_fast", model_kwargs=SMALL, epochs=40, batch_size=4,
                                              lr=3e-3, val_every=4), progress=False)
    after = (tmp_path / "metrics.csv").read_text().splitlines()
    assert final["epoch"] == 40 and len(after) == 41
    assert after[: done + 1] == before[: done + 1], "finished epochs are kept, not rerun"


def test_corrupt_or_foreign_checkpoints_are_named(data, tmp_path):
    train(data, tmp_path, cfg(epochs=1), progress=False)
    (tmp_path / "model.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(CheckpointError, match="model.pt"):
        GPNGrasp(str(tmp_path))
    with pytest.raises(CheckpointError, match="another training config"):
        train(data, tmp_path, cfg(epochs=1, lr=1e-4), progress=False)


def play(case, grasp, world):
    """One trial of ``case`` executed with ``grasp`` in ``world``, planned by MCTS-2 with the analytic
    evaluator, at most 2 actions: this file's one call of the episode runner."""
    from more.evaluation.episode import EpisodeConfig, Trial, TrialSetup, run_episode
    from more.planning.planners import TreePlanner
    from more.world import AnalyticGrasp
    from more.world.config import SimConfig
    from more.world.world import World

    with World() as planning:
        setup = TrialSetup(TreePlanner(budget=2), SimConfig(), grasp, AnalyticGrasp(), EpisodeConfig(max_actions=2))
        return run_episode(setup, Trial(case, 0, 0), world, planning)


def test_gpn_evaluator_grasps_a_free_standing_target_at_the_first_action(data, tmp_path, world):
    """A cube alone on the table: nothing in the way of the fingers. The trained GPN calls it graspable,
    so the episode's first action is the GPN's own best grasp (not the planning evaluator's), which
    retrieves the cube: one action, grasped."""
    from more.world.blocks import PALETTE
    from more.world.cases import Case, CaseObject

    train(data, tmp_path, cfg(epochs=2), progress=False)
    gpn = GPNGrasp(str(tmp_path))
    case = Case((CaseObject("cube", tuple(c / 255 for c in PALETTE[0]), (0.5, 0.0, 0.0235), (0, 0, 0)),))
    world.load(case)
    best = gpn.evaluate(world.observe())
    assert best.score > 0.8, f"the trained GPN does not call a free-standing cube graspable: {best}"
    ep = play(case, gpn, world)
    assert (ep.reason, ep.completed, ep.num_actions, ep.grasp_attempts, ep.num_pushes) == ("grasped", 1, 1, 1, 0), ep
    assert ep.actions == f"g {best.row} {best.col} {best.angle_index}"


def test_held_out_evaluation_compares_evaluators(data, tmp_path, world):
    from more.evaluation.gpn_eval import summarise, trial_grasps
    from more.world import AnalyticGrasp

    train(data, tmp_path, cfg(epochs=1), progress=False)
    trials = trial_grasps({"analytic": AnalyticGrasp(), "gpn": GPNGrasp(str(tmp_path))}, 2, 77, targets=2,
                          world=world, progress=False)
    assert len(trials) == 2 * 2 * 2 and set(trials["success"]) <= {0, 1}
    table = summarise(trials).set_index("evaluator")
    assert list(table.index) == ["analytic", "gpn"] and (table["grasps"] == 4).all()
    above = trials[(trials.evaluator == "analytic") & (trials.score > 0.8)]
    assert table.loc["analytic", "above_08"] == len(above)


def test_collection_can_explore_with_the_current_network(data, tmp_path, world):
    from more.learning.gpn.data import KIND_EXECUTED, drop_scene, iter_shards, per_object

    train(data, tmp_path / "m", cfg(epochs=1), progress=False)
    gpn = GPNGrasp(str(tmp_path / "m"))
    config = CollectConfig(objects=5, trials=4, analytic=0.0, model=0.5)
    collect(tmp_path / "d", 1, seed=9, config=config, world=world, model=per_object(gpn), progress=False)
    (_, shard), = list(iter_shards(tmp_path / "d"))
    ex = shard["kind"] == KIND_EXECUTED
    world.load(drop_scene(0, 9, config))
    best = per_object(gpn)(world.observe())[:2]
    got = set(zip(shard["row"][ex][:2].tolist(), shard["col"][ex][:2].tolist(), strict=True))
    assert {(e.row, e.col) for e in best} == got, "the first proposals are the network's best grasps"


def test_gpn_eval_entry_point_composes_and_writes_its_metrics(data, tmp_path):
    """``python -m pipelines.gpn_eval`` through Hydra: every post-check mode of the trained network
    next to the analytic evaluator, each a row of summary.csv and a key of metrics.json."""
    import json  # noqa: PLC0415
    import os  # noqa: PLC0415
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    train(data, tmp_path / "m", cfg(epochs=1), progress=False)
    out = tmp_path / "eval"
    r = subprocess.run([sys.executable, "-m", "pipelines.gpn_eval", f"gpn.model_dir={tmp_path / 'm'}", "scenes=1",
                        "targets=1", "post_checks=[none,reference,stable]", f"out={out}"],
                       cwd=ROOT, capture_output=True, text=True, timeout=300,
                       env={**os.environ, "CI": "1"})
    assert r.returncode == 0, r.stderr[-2000:]
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics) == {"analytic", "gpn_none", "gpn_reference", "gpn_stable"}
    assert all(m["grasps"] == 1 for m in metrics.values()) and (out / "grasps.csv").is_file()
