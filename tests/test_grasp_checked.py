"""The grasp network trained and used under its post-checks: in training, the labels of grasps the
checks would zero are dropped or down-weighted (``TrainConfig.unchecked_weight``); in use, the
evaluator skips the network where the checks zero every grasp, with the estimate it would have given."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from conftest import grasp_data

from more.learning.gpn.data import iter_shards
from more.learning.gpn.evaluator import GPNGrasp
from more.learning.gpn.net import build_gpn, gpn_input
from more.learning.gpn.train import load_scenes, passes_post_checks
from more.world.analytic_grasp import AnalyticGrasp
from more.world.grasp import N_ORIENTATIONS
from more.world.observation import Observation


def _square(seg: np.ndarray, label: int, row: int, col: int, half: int = 10) -> None:
    seg[row - half:row + half, col - half:col + half] = label


def _observation(seg: np.ndarray, target: int = 1) -> Observation:
    height = np.where(seg > 0, 0.04, 0.0).astype(np.float32)
    color = np.where(seg[..., None] > 0, 120, 0).astype(np.uint8).repeat(3, axis=2)
    return Observation(color, height, seg.astype(np.int32), target_label=target)


def test_a_label_is_kept_only_where_the_fingers_land_on_free_table():
    seg = np.zeros((224, 224), np.int32)
    _square(seg, 1, 60, 60)                      # a lone block
    _square(seg, 2, 160, 100)                    # two blocks side by side along the columns, touching
    _square(seg, 3, 160, 120)
    obs = _observation(seg)
    lone = [(i, 60, 60) for i in range(N_ORIENTATIONS)]
    across = (0, 160, 100)                       # closing along the columns: a finger on the neighbour
    along = (4, 160, 100)                        # closing along the rows: both fingers on the table
    keep = passes_post_checks(obs, np.array([*lone, across, along]))
    assert keep[:N_ORIENTATIONS].all()
    assert not keep[N_ORIENTATIONS] and keep[N_ORIENTATIONS + 1]


@pytest.fixture(scope="module")
def data(tmp_path_factory, world):
    return grasp_data(tmp_path_factory, world, "grasp-data-checked", scenes=3, seed=5, trials=12)


def test_training_labels_are_weighted_by_the_post_checks(data):
    full, _ = load_scenes(data, unchecked_weight=1.0)
    half, _ = load_scenes(data, unchecked_weight=0.5)
    kept, _ = load_scenes(data, unchecked_weight=0.0)
    dropped = 0
    for (_, shard), f, h, k in zip(iter_shards(data), full, half, kept, strict=True):
        obs = Observation(shard["color"], shard["height"].astype(np.float32), shard["seg"].astype(np.int32))
        ok = passes_post_checks(obs, f.idx)
        assert len(f.idx) == len(shard["row"]) and np.array_equal(f.weight, shard["weight"])
        np.testing.assert_array_equal(h.weight, np.where(ok, f.weight, 0.5 * f.weight))
        np.testing.assert_array_equal(k.idx, f.idx[ok])
        np.testing.assert_array_equal(k.label, f.label[ok])
        np.testing.assert_array_equal(k.executed, f.executed[ok])
        dropped += int((~ok).sum())
    assert dropped and sum(len(k.idx) for k in kept)  # both kinds of label occur


class _Counting(torch.nn.Module):
    def __init__(self, net: torch.nn.Module) -> None:
        super().__init__()
        self.net, self.calls = net, 0

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        self.calls += 1
        return self.net(x)


def _brute_force(model: torch.nn.Module, obs: Observation) -> tuple[float, int, int, int]:
    with torch.no_grad():
        q = model(gpn_input(obs)[None])[0].numpy()
    rows, cols, factor = AnalyticGrasp().post_checks(obs)
    values = q[:, rows, cols] * factor
    i, k = np.unravel_index(int(np.argmax(values)), values.shape)
    return float(values[i, k]), int(rows[k]), int(cols[k]), int(i)


def test_the_evaluator_skips_the_network_only_where_the_checks_zero_every_grasp():
    torch.manual_seed(0)
    model = _Counting(build_gpn("gpn_fast", width=16, fpn_channels=32)).eval()
    evaluator = GPNGrasp.from_module(model, post_checks="stable", device="cpu")
    boxed = np.zeros((224, 224), np.int32)
    boxed[70:150, 70:150] = 2                    # the target inside another block's footprint
    _square(boxed, 1, 110, 110)
    free = np.zeros((224, 224), np.int32)
    _square(free, 1, 110, 110)
    for seg, calls in ((boxed, 0), (free, 1)):
        obs = _observation(seg)
        model.calls = 0
        got = evaluator.evaluate(obs)
        assert model.calls == calls
        score, row, col, i = _brute_force(model.net, obs)
        assert (got.score, got.row, got.col, got.angle_index) == pytest.approx((score, row, col, i), abs=1e-6)
