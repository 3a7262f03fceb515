"""The per-state push network's read-out, labels and training (``PPNState``): the fast read-out equals
a brute-force evaluation of the same values, the labels carried into the world frame are the paper's
labels, a batch of tree nodes gives the loss of its records taken one at a time, the symmetry
augmentation moves images and pushes alike, and a tiny network learns to rank a planted best push."""

from __future__ import annotations

import cv2
import numpy as np
import pandas as pd
import pytest
import torch
import torch.nn.functional as F

from more.learning.ppn.data import PushData, StateLabels
from more.learning.ppn.labels import (
    OFFSET,
    PushGeometry,
    direction_blend,
    label_maps,
    rotation,
    start_in_push_frame,
    symmetric_push,
    symmetry,
    world_label_maps,
)
from more.learning.ppn.losses import state_loss
from more.learning.ppn.net import build_ppn
from more.learning.ppn.prior import direction_values, score_pushes

TINY = {"width": 8, "fpn_channels": 8, "input_size": 64}


def random_pushes(n: int, seed: int = 0) -> list[PushGeometry]:
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        r, c = rng.integers(16, 208, 2)
        a = rng.uniform(0, 2 * np.pi)
        out.append(PushGeometry(int(r), int(c), int(round(r + 50 * np.sin(a))), int(round(c + 50 * np.cos(a)))))
    return out + [PushGeometry(3, 3, 3, 53), PushGeometry(220, 220, 170, 220)]  # windows clipped at the border


def brute_force(coarse: np.ndarray, push: PushGeometry) -> float:
    """Upsample every channel to 224 x 224, blend the two directions around the push's, take the
    7 x 7 window's max: the definition, no shortcut."""
    full = F.interpolate(torch.from_numpy(coarse)[None], size=(224, 224), mode="bilinear", align_corners=False)[0]
    angle = np.degrees(np.arctan2(push.r1 - push.r0, push.c1 - push.c0)) % 360
    k0 = int(angle // 22.5) % 16
    a = angle / 22.5 - np.floor(angle / 22.5)
    blend = (1 - a) * full[k0] + a * full[(k0 + 1) % 16]
    return float(blend[max(push.r0 - 3, 0):push.r0 + 4, max(push.c0 - 3, 0):push.c0 + 4].max())


def test_the_read_out_equals_a_brute_force_evaluation():
    coarse = np.random.default_rng(1).normal(size=(16, 56, 56)).astype(np.float32)
    pushes = random_pushes(30)
    fast = direction_values(coarse, pushes)
    np.testing.assert_allclose(fast, [brute_force(coarse, p) for p in pushes], rtol=0, atol=1e-5)


def test_direction_blend_is_circular_and_exact_on_a_channel():
    assert direction_blend(0.0, 16) == (0, 1, 0.0)
    assert direction_blend(-22.5, 16) == (15, 0, 0.0)
    k0, k1, a = direction_blend(359.0, 16)
    assert (k0, k1) == (15, 0) and a == pytest.approx(1 - 1 / 22.5)


def test_score_pushes_runs_the_state_once_and_reads_every_candidate():
    torch.manual_seed(0)
    model = build_ppn("ppn_state", **TINY).eval()
    target = np.zeros((224, 224), np.uint8)
    target[100:120, 100:130] = 255
    objects = target.copy()
    calls = []
    model.register_forward_hook(lambda m, i, o: calls.append(i[0].shape))
    values = score_pushes(model, target, objects, random_pushes(20), clip=False)
    assert calls == [(1, 2, 64, 64)] and values.shape == (22,)
    with torch.inference_mode():
        coarse = model(torch.from_numpy(np.stack([target, objects]).astype(np.float32)[None] / 255))
    assert coarse.shape[1] == 16


def to_push_frame_map(world: np.ndarray, push: PushGeometry) -> np.ndarray:
    padded = np.zeros((320, 320), np.float32)
    padded[OFFSET:OFFSET + 224, OFFSET:OFFSET + 224] = world
    return cv2.warpAffine(padded, rotation(push.degrees), (320, 320), flags=cv2.INTER_NEAREST)


@pytest.mark.parametrize("push", [PushGeometry(110, 60, 110, 110), PushGeometry(150, 150, 110, 120),
                                  PushGeometry(80, 140, 120, 100)])
def test_labels_in_the_world_frame_are_the_papers_labels(push):
    """A hand-made state (a block in front of the push, one beside it): the world-frame maps, taken
    back into the push frame, are the paper's maps wherever the image is (nearest resampling aside),
    and the label patch sits on the push's start pixel."""
    objects = np.zeros((224, 224), np.uint8)
    objects[95:125, 95:125] = 255
    objects[150:170, 60:90] = 50
    target, weight = world_label_maps(objects, push, 0.9, 20)
    assert weight[push.r0, push.c0] == 20.0 and target[push.r0, push.c0] == pytest.approx(0.9)
    paper_t, paper_w = label_maps(objects, push, 0.9, 20)
    inside = to_push_frame_map(np.ones((224, 224), np.float32), push) > 0
    back_w, back_t = to_push_frame_map(weight, push), to_push_frame_map(target, push)
    agree = np.isclose(back_w, paper_w) & np.isclose(back_t, paper_t)
    assert agree[inside].mean() > 0.98
    r, c = (int(round(v)) for v in start_in_push_frame(push))
    assert paper_w[r, c] == back_w[r, c] == 20.0


def test_the_symmetries_move_images_and_pushes_alike():
    image = np.zeros((224, 224), np.uint8)
    push = PushGeometry(40, 170, 60, 120)
    image[push.r0, push.c0], image[push.r1, push.c1] = 1, 2
    seen = set()
    for turns in range(4):
        for flip in (False, True):
            moved, p = symmetry(image, turns, flip), symmetric_push(push, turns, flip)
            assert moved[p.r0, p.c0] == 1 and moved[p.r1, p.c1] == 2
            seen.add((p.r0, p.c0))
    assert len(seen) == 8, "eight different symmetries"


def small_data() -> PushData:
    """Two tree nodes of a hand-made state: 3 children and 2 children."""
    objects = np.zeros((2, 224, 224), np.uint8)
    objects[:, 95:125, 95:125] = 255
    objects[1, 150:170, 60:90] = 50
    target = np.where(objects == 255, 255, 0).astype(np.uint8)
    rows = [(0, 110, 60, 110, 110, 0.9, 12), (0, 80, 110, 130, 110, 0.3, 3), (0, 140, 110, 90, 110, 0.1, 1),
            (1, 110, 150, 110, 100, 1.1, 30), (1, 60, 60, 100, 90, 0.0, 2)]
    records = pd.DataFrame([dict(parent=p, r0=a, c0=b, r1=c, c1=d, label=lab, visits=v, depth=0, root=f"n{p}",
                                 arrangement="x") for p, a, b, c, d, lab, v in rows])
    return PushData(records, target, objects)


def test_a_batch_of_nodes_gives_the_loss_of_its_records_one_at_a_time():
    torch.manual_seed(0)
    model = build_ppn("ppn_state", **TINY).eval()
    data = small_data()
    groups = data.nodes(np.arange(5))
    assert [list(g) for g in groups] == [[0, 1, 2], [3, 4]]
    x, labels = data.node_batch(groups, 64)
    with torch.no_grad():
        batched = float(state_loss(model(x), labels, 0.8))
        alone = []
        for b, group in enumerate(groups):
            for j in range(len(group)):
                i = int(np.flatnonzero(labels.index == b)[j])
                one = StateLabels(torch.tensor([0]), labels.degrees[i:i + 1], labels.target[i:i + 1],
                                  labels.weight[i:i + 1])
                alone.append(float(state_loss(model(x[b:b + 1]), one, 0.8)))
    assert batched == pytest.approx(np.mean(alone), rel=1e-5)


def test_a_tiny_network_learns_to_rank_a_planted_best_push_first():
    """Every training state holds the same block; of its candidate pushes one (from the left, towards
    it) always returns 1.1, the others 0: trained a few hundred steps, the network ranks it first
    on a state it never saw (the block moved)."""
    torch.manual_seed(0)
    model = build_ppn("ppn_state", width=8, fpn_channels=8, input_size=112)
    rng = np.random.default_rng(0)
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)

    def state(r: int, c: int):
        objects = np.zeros((224, 224), np.uint8)
        objects[r - 12:r + 12, c - 12:c + 12] = 255
        pushes = [PushGeometry(r, c - 30, r, c + 20), PushGeometry(r - 30, c, r + 20, c),
                  PushGeometry(r, c + 30, r, c - 20), PushGeometry(r + 30, c, r - 20, c)]
        return objects, pushes

    for _ in range(150):
        objects, pushes = state(int(rng.integers(60, 160)), int(rng.integers(60, 160)))
        records = pd.DataFrame([dict(parent=0, r0=p.r0, c0=p.c0, r1=p.r1, c1=p.c1, label=1.1 if k == 0 else 0.0,
                                     visits=20, depth=0, root="r", arrangement="x") for k, p in enumerate(pushes)])
        data = PushData(records, objects[None], objects[None])
        x, labels = data.node_batch(data.nodes(np.arange(4)), 112)
        loss = state_loss(model(x), labels, 0.8)
        opt.zero_grad()
        loss.backward()
        opt.step()
    model.eval()
    objects, pushes = state(170, 70)
    values = score_pushes(model, objects, objects, pushes, clip=False)
    assert int(np.argmax(values)) == 0 and values[0] > 0.5 and values[1:].max() < values[0] - 0.3, values
