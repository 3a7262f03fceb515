"""Push dataset shards: a hand-built tree round trips exactly; broken shards are named."""

import json

import numpy as np
import pytest

from more.learning.datasets import DatasetError
from more.learning.ppn.store import ShardWriter, iter_shards, read_shard, shard_paths, write_manifest
from more.search.types import Node, Step
from more.world.observation import Observation
from more.world.pushes import Push


def obs(k: int) -> Observation:
    seg = np.zeros((224, 224), np.int32)
    seg[10 + k:30 + k, 40:60] = 1  # the target moves with k
    seg[100:120, 100 + k:130] = 2
    return Observation(np.zeros((224, 224, 3), np.uint8), np.zeros((224, 224), np.float32), seg)


def tree() -> Node:
    """root -> a (-> a1, a2), b; returns are made up, b is a leaf."""
    root = Node(Step(None, obs(0)), 0, visits=5, returns=[0.1] * 5)
    pa, pb = Push((50, 50), (50, 100), 1), Push((60, 200), (60, 250), 2)
    a = Node(Step(None, obs(1), reward=0.1), 1, pa, root, visits=3, returns=[0.2, 0.9, 0.4])
    b = Node(Step(None, obs(2), reward=0.05), 1, pb, root, visits=2, returns=[0.05, 0.3])
    root.children = {pa: a, pb: b}
    p1, p2 = Push((70, 70), (120, 70), 1), Push((80, 80), (80, 30), 2)
    a.children = {p1: Node(Step(None, obs(3), reward=1.2), 2, p1, a, visits=1, returns=[1.2]),
                  p2: Node(Step(None, obs(4), reward=0.0), 2, p2, a, visits=1, returns=[0.0])}
    return root


def test_tree_round_trips_through_a_shard(tmp_path):
    w = ShardWriter()
    assert w.add_tree(tree()) == 4
    assert w.add_tree(tree()) == 4
    w.write(tmp_path / "x-s0-t0", {"arrangement": "x", "completed": 1})
    s = read_shard(tmp_path / "x-s0-t0")
    r = s.records
    assert list(r["decision"]) == [0, 0, 0, 0, 1, 1, 1, 1]
    assert list(r["depth"][:4]) == [0, 0, 1, 1]  # breadth first
    np.testing.assert_allclose(r["label"][:4], [0.9, 0.3, 1.2, 0.0], rtol=1e-6)  # best return from each child
    assert list(r["visits"][:4]) == [3, 2, 1, 1]
    assert list(r[["r0", "c0", "r1", "c1"]].iloc[3]) == [80, 80, 80, 30]
    assert s.meta["records"] == 8 and s.meta["images"] == 10 and s.meta["decisions"] == 2
    # images: the child of one record is the parent of the next level's records
    first = r.iloc[:4]
    assert first["parent"].iloc[2] == first["child"].iloc[0]
    np.testing.assert_array_equal(s.target[first["child"].iloc[2]], np.where(obs(3).target_mask, 255, 0))
    np.testing.assert_array_equal(s.objects[first["parent"].iloc[0]], obs(0).relabelled_mask())
    assert s.objects.dtype == np.uint8 and s.target.shape == (10, 224, 224)


def test_manifest_counts_and_partial_shards_are_invisible(tmp_path):
    for name in ("a-s0-t0", "b-s1-t0"):
        w = ShardWriter()
        w.add_tree(tree())
        w.write(tmp_path / name, {"arrangement": name[0], "completed": 0})
    (tmp_path / ".c-s0-t0.tmp123").mkdir()  # what a killed writer leaves behind
    assert [p.name for p in shard_paths(tmp_path)] == ["a-s0-t0", "b-s1-t0"]
    m = write_manifest(tmp_path, {"planner": "x"}, seed=3)
    assert (m["shards"], m["records"], m["images"], m["decisions"]) == (2, 8, 10, 2)
    assert json.loads((tmp_path / "manifest.json").read_text()) == json.loads(json.dumps(m))
    assert len(list(iter_shards(tmp_path))) == 2


def test_corrupt_shard_is_named(tmp_path):
    w = ShardWriter()
    w.add_tree(tree())
    w.write(tmp_path / "a-s0-t0", {"arrangement": "a"})
    (tmp_path / "a-s0-t0" / "images.npz").write_bytes(b"not a zip")
    with pytest.raises(DatasetError, match="a-s0-t0"):
        read_shard(tmp_path / "a-s0-t0")
    with pytest.raises(DatasetError, match="no push shards"):
        list(iter_shards(tmp_path / "empty"))
