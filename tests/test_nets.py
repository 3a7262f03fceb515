"""Networks: ResNet-FPN backbone shapes and memory formats, the GPN rotation convention (against OpenCV
and against an orientation detector), input normalisation, ``best_grasp``, and a few real training
steps of GPNFast."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
import torch
import torch.nn.functional as F

from more.learning.backbone import ResNetFPN
from more.learning.gpn.net import (
    COLOR_MEAN,
    COLOR_STD,
    RAW_ZERO,
    GPNFast,
    GPNPaper,
    best_grasp,
    build_gpn,
    gpn_input,
    orientation_angles,
    rotate,
)
from more.world.observation import Observation

# tiny configurations keep the whole file to a few seconds on 2 cores
TINY_PAPER = dict(width=8, fpn_channels=16, head_channels=(16, 8, 8))


@pytest.fixture(autouse=True)
def _seed():
    torch.manual_seed(0)


# ---------------------------------------------------------------- backbone


@pytest.mark.parametrize("depth", [18, 34])
@pytest.mark.parametrize(("width", "fpn", "size"), [(8, 16, (64, 64)), (16, 32, (96, 128)), (8, 24, (100, 70))])
def test_backbone_p2_is_stride_4(depth, width, fpn, size):
    net = ResNetFPN(depth=depth, width=width, in_channels=4, fpn_channels=fpn).eval()
    h, w = size
    with torch.no_grad():
        stem, p2 = net.features(torch.randn(2, 4, h, w))
    assert stem.shape == (2, width, math.ceil(h / 2), math.ceil(w / 2))
    assert p2.shape == (2, fpn, math.ceil(h / 4), math.ceil(w / 4))
    assert torch.equal(net(torch.zeros(1, 4, h, w)), net.features(torch.zeros(1, 4, h, w))[1])


def test_backbone_depths_have_the_resnet_block_counts():
    for depth, blocks in [(18, [2, 2, 2, 2]), (34, [3, 4, 6, 3])]:
        body = ResNetFPN(depth=depth, width=8, fpn_channels=8).body
        assert [len(layer) for layer in (body.layer1, body.layer2, body.layer3, body.layer4)] == blocks
    with pytest.raises(ValueError):
        ResNetFPN(depth=50)


@pytest.mark.parametrize("depth", [18, 34])
@pytest.mark.parametrize("norm", ["batch", "frozen"])
def test_backbone_channels_last_matches_contiguous(depth, norm):
    net = ResNetFPN(depth=depth, width=8, in_channels=4, fpn_channels=16, norm=norm).eval()
    x = torch.randn(2, 4, 64, 64)
    with torch.no_grad():
        ref = net(x)
        net_cl = net.to(memory_format=torch.channels_last)
        out = net_cl(x.contiguous(memory_format=torch.channels_last))
    assert torch.allclose(out, ref, rtol=1e-4, atol=1e-4 * float(ref.abs().max()))


@pytest.mark.parametrize("depth", [18, 34])
@pytest.mark.parametrize("norm", ["batch", "frozen"])
def test_gradient_reaches_the_first_conv(depth, norm):
    net = ResNetFPN(depth=depth, width=8, in_channels=4, fpn_channels=16, norm=norm)
    out = net(torch.randn(2, 4, 64, 64))
    assert torch.isfinite(out).all()
    out.square().mean().backward()
    grad = net.body.conv1.weight.grad
    assert grad is not None and torch.isfinite(grad).all() and grad.abs().sum() > 0


def test_frozen_norm_is_identity_and_batch_norm_is_trainable():
    frozen = ResNetFPN(width=8, fpn_channels=8, norm="frozen")
    batch = ResNetFPN(width=8, fpn_channels=8, norm="batch")
    assert not any(isinstance(m, torch.nn.BatchNorm2d) for m in frozen.modules())
    assert sum(isinstance(m, torch.nn.BatchNorm2d) for m in batch.modules()) > 0
    with pytest.raises(ValueError):
        ResNetFPN(norm="group")  # type: ignore[arg-type]


# ---------------------------------------------------------------- rotation convention


def _line(
    size: int, angle: float, length: int, both_ways: bool = False, centre: tuple[float, float] | None = None
) -> torch.Tensor:
    """``[size, size]`` image with a line from ``centre`` (default: the image centre, (size-1)/2) toward
    the image-plane direction (d_row, d_col) = (sin, cos) of ``angle``; ``both_ways``: also backward."""
    img = torch.zeros(size, size)
    cr, cc = centre if centre is not None else ((size - 1) / 2, (size - 1) / 2)
    for t in np.linspace(-length if both_ways else 0, length, 8 * length):
        img[round(cr + t * math.sin(angle)), round(cc + t * math.cos(angle))] = 1.0
    return img


@pytest.mark.parametrize("i", [1, 2, 4, 6, 11])
def test_rotation_for_orientation_i_puts_its_closing_axis_along_plus_col(i):
    size, length = 65, 20
    angle = float(orientation_angles()[i])
    img = _line(size, angle, length)  # a one-sided ray: a flipped rotation cannot map it to +col
    out = rotate(img[None, None], torch.tensor([angle]))[0, 0]
    rows, cols = torch.nonzero(out > 0.5, as_tuple=True)
    c = (size - 1) // 2
    assert rows.numel() > 0
    assert (rows - c).abs().max() <= 1  # on the centre row
    assert cols.min() >= c - 1 and cols.max() >= c + length - 2  # pointing to +col
    assert out.sum() >= 0.6 * img.sum()


def test_rotate_matches_opencv_positive_angle():
    rng = np.random.default_rng(0)
    img = cv2.GaussianBlur(rng.random((64, 80)).astype(np.float32), (0, 0), 3)
    for deg in (22.5, 45.0, 90.0, 157.5):
        m = cv2.getRotationMatrix2D((79 / 2, 63 / 2), deg, 1.0)
        ref = cv2.warpAffine(img, m, (80, 64), flags=cv2.INTER_LINEAR)
        out = rotate(torch.from_numpy(img)[None, None], torch.tensor([math.radians(deg)]), "bilinear")[0, 0]
        assert np.abs(out.numpy() - ref)[10:-10, 10:-10].max() < 1e-4


def test_rotating_back_recovers_the_input():
    x = torch.randn(1, 3, 64, 64)
    quarter = torch.tensor([math.pi / 2])
    assert torch.equal(rotate(rotate(x, quarter), -quarter), x)  # nearest, multiple of pi/2: exact
    r, c = torch.meshgrid(torch.arange(72.0), torch.arange(72.0), indexing="ij")
    smooth = (torch.sin(r / 5.0) * torch.cos(c / 7.0) + 0.5 * torch.sin((r + c) / 9.0))[None, None]
    eighth = torch.tensor([math.pi / 8])
    back = rotate(rotate(smooth, eighth), -eighth)
    interior = (slice(None), slice(None), slice(16, -16), slice(16, -16))
    assert (back - smooth)[interior].abs().max() < 0.25 * smooth[interior].abs().max()
    back = rotate(rotate(smooth, eighth, "bilinear"), -eighth, "bilinear")
    assert (back - smooth)[interior].abs().max() < 0.03 * smooth[interior].abs().max()


class _AlongColumnDetector(torch.nn.Module):
    """Stands in for GPNPaper's net: responds to channel-0 structure along the columns of its (rotated)
    input, as the 13 x 63 finger kernels do."""

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.conv2d(x[:, :1], torch.ones(1, 1, 1, 31), padding=(0, 15))


@pytest.mark.parametrize("i", [0, 3, 5, 6])
def test_gpn_paper_orientation_i_sees_a_line_at_angle_i(i):
    """Checks both rotations: the input one (which orientation responds) and the one back (where)."""
    model = GPNPaper(**TINY_PAPER).eval()
    model.net = _AlongColumnDetector()
    angle = float(orientation_angles()[i])
    x = torch.zeros(1, 4, 224, 224)
    at = (70, 150)  # off-centre: a wrong back-rotation moves the response elsewhere
    x[0, 0] = _line(224, angle, 15, both_ways=True, centre=at)  # 31 px long, as long as the detector
    with torch.no_grad():
        q = model(x)[0]
    assert q.shape == (16, 224, 224)
    near = q[:, at[0] - 2 : at[0] + 3, at[1] - 2 : at[1] + 3].amax(dim=(1, 2))
    assert int(near.argmax()) % 8 == i % 8
    assert near[i] > 2 * near[(i + 4) % 16]  # the perpendicular jaw sees (almost) nothing
    peak = divmod(int(q[i].argmax()), 224)
    assert abs(peak[0] - at[0]) <= 2 and abs(peak[1] - at[1]) <= 2


def test_gpn_paper_pads_with_raw_zero():
    model = GPNPaper(**TINY_PAPER)
    padded, top, left = model.pad(torch.ones(1, 4, 224, 224))
    assert padded.shape == (1, 4, 320, 320) and (top, left) == (48, 48)
    assert torch.allclose(padded[0, :, 0, 0], torch.tensor(RAW_ZERO))
    assert RAW_ZERO[0] == pytest.approx(-COLOR_MEAN[0] / COLOR_STD[0])
    assert torch.equal(padded[:, :, 48:272, 48:272], torch.ones(1, 4, 224, 224))


# ---------------------------------------------------------------- models


def built_twice(name: str, seed: int, x: torch.Tensor, **kwargs):
    """The network ``name`` built twice from ``seed``; its outputs on ``x`` are finite and equal."""
    torch.manual_seed(seed)
    a = build_gpn(name, **kwargs).eval()
    torch.manual_seed(seed)
    b = build_gpn(name, **kwargs).eval()
    with torch.no_grad():
        ya, yb = a(x), b(x)
    assert ya.shape == (len(x), 16, 224, 224) and torch.isfinite(ya).all() and torch.equal(ya, yb)
    return a, ya


def test_gpn_fast_shape_finite_deterministic_and_symmetric():
    x = torch.randn(2, 4, 224, 224)
    a, ya = built_twice("gpn_fast", 3, x)
    assert isinstance(a, GPNFast)
    assert torch.equal(ya[:, :8], ya[:, 8:])  # i and i + 8 are the same jaw pose
    with torch.no_grad():
        y4 = build_gpn("gpn_fast", out_stride=4, tie_opposite=False).eval()(x[:1])
        ycl = a.to(memory_format=torch.channels_last)(x)  # converts x inside
    assert y4.shape == (1, 16, 224, 224) and torch.isfinite(y4).all()
    assert torch.allclose(ycl, ya, rtol=1e-4, atol=1e-5)


def test_gpn_paper_shape_finite_deterministic():
    a, _ = built_twice("gpn_paper", 5, torch.randn(1, 4, 224, 224), **TINY_PAPER)
    assert isinstance(a, GPNPaper)
    head = a.net.head
    kernels = [m.kernel_size for m in head.finger if isinstance(m, torch.nn.Conv2d)]
    assert kernels == [(13, 63), (13, 63), (1, 1), (1, 1)]
    assert all(m.bias is None for m in head.modules() if isinstance(m, torch.nn.Conv2d))


@pytest.mark.parametrize("seed", [0, 1])
def test_gpn_paper_gradient_reaches_the_first_conv(seed):
    torch.manual_seed(seed)
    model = GPNPaper(**TINY_PAPER, padded_size=96)  # a 64 x 64 input keeps this cheap
    out = model(torch.randn(1, 4, 64, 64))
    assert out.shape == (1, 16, 64, 64)
    out.mean().backward()
    grad = model.net.backbone.body.conv1.weight.grad
    assert grad is not None and torch.isfinite(grad).all() and grad.abs().sum() > 0


def test_build_gpn_rejects_unknown_names():
    with pytest.raises(ValueError):
        build_gpn("gpn_huge")


def test_gpn_fast_training_steps_reduce_smooth_l1():
    """VPG-style sparse labels: a few labelled (orientation, pixel) entries per image, weighted loss."""
    torch.manual_seed(0)
    model = GPNFast(width=8, fpn_channels=16)
    x = torch.randn(4, 4, 64, 64)
    target = torch.zeros(4, 16, 64, 64)
    weight = torch.zeros(4, 16, 64, 64)
    g = torch.Generator().manual_seed(1)
    for b in range(4):
        for _ in range(6):
            i, r, c = (int(v) for v in torch.randint(0, 64, (3,), generator=g))
            label = float(torch.rand(1, generator=g) > 0.5)
            target[b, [i % 16, (i + 8) % 16], r, c] = label
            weight[b, [i % 16, (i + 8) % 16], r, c] = 2.0 if label > 0 else 1.0
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)

    def loss_fn() -> torch.Tensor:
        per = F.smooth_l1_loss(model(x), target, reduction="none")
        return (per * weight).sum() / weight.sum()

    losses = []
    for _ in range(12):
        loss = loss_fn()
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    assert all(math.isfinite(v) for v in losses)
    assert losses[-1] < 0.5 * losses[0]


# ---------------------------------------------------------------- input and best grasp


def test_gpn_input_normalisation():
    h = w = 224
    color = np.zeros((h, w, 3), np.uint8)
    color[...] = (255, 0, 128)
    height = np.full((h, w), 0.0019 + 0.0091, np.float32)
    height[0, 0] = 0.0
    x = gpn_input(Observation(color, height, np.zeros((h, w), np.int32)))
    assert x.shape == (4, h, w) and x.dtype == torch.float32
    expected = [(1.0 - 0.0241) / 0.1122, (0.0 - 0.0213) / 0.0988, (128 / 255 - 0.0165) / 0.0819, 1.0]
    assert torch.allclose(x[:, 5, 7], torch.tensor(expected), atol=1e-5)
    assert x[3, 0, 0].item() == pytest.approx(-0.0019 / 0.0091, abs=1e-6)
    empty = Observation(np.zeros((h, w, 3), np.uint8), np.zeros((h, w), np.float32), np.zeros((h, w), np.int32))
    black = gpn_input(empty)
    assert torch.allclose(black[:, 0, 0], torch.tensor(RAW_ZERO), atol=1e-6)


def test_best_grasp_picks_the_argmax_and_respects_valid():
    rng = np.random.default_rng(0)
    q = rng.random((16, 32, 32)).astype(np.float32)
    q[5, 7, 9] = 3.0
    q[12, 20, 21] = 2.0
    assert best_grasp(q) == (pytest.approx(3.0), 7, 9, 5)
    assert best_grasp(torch.from_numpy(q)) == (pytest.approx(3.0), 7, 9, 5)
    valid = np.ones((32, 32), bool)
    valid[7, 9] = False
    assert best_grasp(q, valid) == (pytest.approx(2.0), 20, 21, 12)
    valid3 = np.zeros((16, 32, 32), bool)
    valid3[3] = True
    score, row, col, i = best_grasp(q, valid3)
    assert i == 3 and score == pytest.approx(q[3].max()) and q[3, row, col] == q[3].max()
    assert best_grasp(q, np.zeros((32, 32), bool)) == (0.0, 0, 0, 0)
