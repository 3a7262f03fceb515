"""Grasp data collection with real PyBullet: labels, shards, resuming after a kill, corrupt files,
and the orientation convention shared by labels, augmentation and execution."""

from __future__ import annotations

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from more.learning.datasets import DatasetError
from more.learning.gpn.data import (
    KIND_COLLISION,
    KIND_EXECUTED,
    KIND_MIRROR,
    CollectConfig,
    collect,
    iter_shards,
    read_shard,
    shard_path,
)
from more.world import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from more.world.observation import Observation

ROOT = Path(__file__).resolve().parents[1]
TINY = CollectConfig(objects=6, trials=6)
BLUE = tuple(c / 255 for c in PALETTE[0])


def test_labels_pair_each_grasp_with_its_mirror_and_collision_negatives(tmp_path, world):
    manifest = collect(tmp_path, 2, seed=3, config=TINY, world=world, progress=False)
    assert manifest["scenes"] == 2 and manifest["executed"] == 12
    for _, d in iter_shards(tmp_path):
        ex = np.flatnonzero(d["kind"] == KIND_EXECUTED)
        mirror = np.flatnonzero(d["kind"] == KIND_MIRROR)
        assert len(ex) == len(mirror) == TINY.trials
        # each executed grasp is followed by its mirror: same pixel and label, orientation + 8
        assert (d["orientation"][mirror] == (d["orientation"][ex] + 8) % 16).all()
        assert (d["label"][mirror] == d["label"][ex]).all() and (d["row"][mirror] == d["row"][ex]).all()
        assert (d["weight"][ex] == np.where(d["label"][ex] > 0, 2.0, 1.0)).all()
        neg = d["kind"] == KIND_COLLISION
        assert neg.any() and (d["label"][neg] == 0).all()
        assert (d["seg"][d["row"], d["col"]] > 0).all(), "every grasp is centred on an object"
    assert 0 < manifest["successes"] < manifest["executed"], "exploration yields successes and failures"


def test_killed_collection_resumes_exactly(tmp_path):
    clean, killed = tmp_path / "clean", tmp_path / "killed"
    code = ("import sys; from more.learning.gpn.data import collect, CollectConfig; "
            "collect(sys.argv[1], 3, seed=1, config=CollectConfig(objects=6, trials=6), progress=False)")
    proc = subprocess.Popen([sys.executable, "-c", code, str(killed)], cwd=ROOT)
    deadline = time.monotonic() + 120  # a test's own guard, not simulation logic
    while not shard_path(killed, 0).exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.3)  # into the next scene
    proc.kill()
    proc.wait()
    assert shard_path(killed, 0).exists() and not shard_path(killed, 2).exists()
    collect(killed, 3, seed=1, config=CollectConfig(objects=6, trials=6), progress=False)
    collect(clean, 3, seed=1, config=CollectConfig(objects=6, trials=6), progress=False)
    assert sorted(p.name for p in killed.glob("scene-*.npz")) == sorted(p.name for p in clean.glob("scene-*.npz"))
    for i in range(3):
        a, b = read_shard(shard_path(killed, i)), read_shard(shard_path(clean, i))
        for k in a:
            np.testing.assert_array_equal(a[k], b[k], err_msg=f"scene {i} {k}")


def test_corrupt_shard_names_the_file(tmp_path, world):
    collect(tmp_path, 1, seed=0, config=TINY, world=world, progress=False)
    path = shard_path(tmp_path, 0)
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(DatasetError, match=path.name):
        list(iter_shards(tmp_path))
    with pytest.raises(DatasetError, match="other settings"):
        collect(tmp_path, 1, seed=0, config=CollectConfig(objects=5, trials=6), world=world, progress=False)


def _rect(yaw: float) -> Case:
    return Case((CaseObject("rect", BLUE, (0.5, 0.0, 0.0235), (0, 0, yaw)),))


def test_orientation_i_closes_along_image_angle_i_pi_over_8(world):
    # a rect at yaw pi/8 has its short side along world (cos, sin)(pi/8) = pixels (d_row, d_col)
    # (cos, sin)(pi/8): image angle pi/2 - pi/8 = 3 pi/8 -> only orientation 3 (or 11) fits the jaw
    case = _rect(math.pi / 8)
    world.load(case)
    z = float(world.observe().height.max())
    results = {}
    for i in (3, 7, 11):
        world.load(case)
        results[i] = world.grasp((0.5, 0.0), i * math.pi / 8, z).success
    assert results == {3: True, 7: False, 11: True}
    world.load(case)
    assert AnalyticGrasp().evaluate(world.observe()).angle_index % 8 == 3


def test_augmentation_remaps_orientations_consistently(world):
    from more.learning.gpn.train import augment

    world.load(_rect(math.pi / 8))
    obs = world.observe()
    best = AnalyticGrasp().evaluate(obs).angle_index % 8
    stack = torch.from_numpy(np.stack([obs.seg.astype(np.float32), obs.height], axis=0))
    idx = np.array([[best, 0, 0]])
    for k, flip in ((1, False), (2, False), (3, True), (0, True)):
        x, new = augment(stack, idx, k, flip)
        moved = Observation(obs.color, x[1].numpy().copy(), x[0].numpy().astype(np.int32).copy())
        assert AnalyticGrasp().evaluate(moved).angle_index % 8 == new[0, 0] % 8, (k, flip)


def test_two_workers_collect_the_same_shards_as_one(tmp_path, world):
    config = CollectConfig(objects=4, trials=6)
    collect(tmp_path / "one", 3, seed=7, config=config, world=world, progress=False)
    collect(tmp_path / "two", 3, seed=7, config=config, world=world, progress=False, workers=2)
    for i in range(3):
        a, b = read_shard(shard_path(tmp_path / "one", i)), read_shard(shard_path(tmp_path / "two", i))
        assert all(np.array_equal(a[k], b[k]) for k in a), f"scene {i}"
