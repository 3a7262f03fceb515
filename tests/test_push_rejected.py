"""Pushes the search rejects are training data (``more.learning.ppn.store.REJECTED_FAULTS``): a
PPN trained on a planted tree with a rejected push ranks that push last."""

from __future__ import annotations

import numpy as np
import torch
from test_memory import BOXED
from test_push_train import TINY_MODEL

from more.learning.ppn.data import PushData
from more.learning.ppn.labels import PushGeometry
from more.learning.ppn.losses import state_loss
from more.learning.ppn.net import build_ppn
from more.learning.ppn.prior import score_pushes
from more.learning.ppn.store import REJECTED_CHILD, REJECTED_VISITS, ShardWriter
from more.search.types import Node, Step
from more.world.pushes import SamplerConfig, sample_pushes


def _planted_tree(world, rejected_fault: str) -> tuple[Node, list, object]:
    """The boxed-in case's root with three children of return 0.6 and the fourth candidate pruned
    with ``rejected_fault``."""
    world.load(BOXED)
    obs = world.observe()
    pushes = sample_pushes(obs, np.random.default_rng(0), SamplerConfig())
    # four pushes from different sides of the block group
    picked = [max(pushes, key=lambda p, k=k: np.dot(p.direction, d)) for k, d in
              enumerate([(1, 0), (-1, 0), (0, 1), (0, -1)])]
    root = Node(step=Step(state=None, observation=obs), depth=0)
    for push in picked[:3]:
        root.children[push] = Node(step=Step(state=None, observation=obs, reward=0.1), depth=1, action=push,
                                   parent=root, visits=10, returns=[0.6])
    root.pruned[picked[3]] = rejected_fault
    return root, picked, obs


def _train_on(tmp_path, root: Node) -> tuple[PushData, torch.nn.Module]:
    writer = ShardWriter()
    writer.add_tree(root)
    (tmp_path / "data").mkdir()
    writer.write(tmp_path / "data" / "shard-000", {"arrangement": "planted"})
    data = PushData.load(tmp_path / "data")
    torch.manual_seed(0)
    model = build_ppn("ppn_state", **TINY_MODEL)
    x, labels = data.node_batch(data.nodes(np.arange(len(data.records))), model.input_size)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    for _ in range(60):
        loss = state_loss(model(x), labels, 0.8)
        opt.zero_grad()
        loss.backward()
        opt.step()
    return data, model.eval()


def test_a_rejected_push_is_a_labelled_record_and_ranks_last(world, tmp_path):
    root, picked, _ = _planted_tree(world, "block_off_table")
    data, model = _train_on(tmp_path, root)
    rejected = data.records[data.records["child"] == REJECTED_CHILD]
    assert len(rejected) == 1 and float(rejected["label"].iloc[0]) == 0.0
    assert int(rejected["visits"].iloc[0]) == REJECTED_VISITS
    geometry = [PushGeometry(*p.start, *p.end) for p in picked]
    with torch.no_grad():
        values = score_pushes(model, data.target[0], data.objects[0], geometry, clip=False)
    assert int(np.argmin(values)) == 3, f"the rejected push should rank last: {values}"


def test_a_push_refused_at_its_start_is_left_to_the_collision_rule(world, tmp_path):
    root, _, _ = _planted_tree(world, "start_in_collision")
    writer = ShardWriter()
    assert writer.add_tree(root) == 3, "only the three simulated children are records"
