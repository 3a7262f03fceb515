"""Grasp proposal networks (GPN): dense grasp scores per pixel and per jaw orientation.

Both models share one interface::

    model(x: Tensor[B, 4, H, W]) -> Tensor[B, 16, H, W]

``x`` is ``gpn_input(obs)`` stacked over a batch (normalised RGB + height, docs/REFERENCE.md §7). Output
channel ``i`` is the score of a grasp centred at that pixel whose closing axis has image-plane angle
``i * pi / 8`` = atan2(d_row, d_col) (``more.world.grasp``), in the *original* image frame. ``i`` and
``i + 8`` are the same jaw pose.

* ``GPNPaper``: the reference design for GPU use (§7): pad to 320, 16 input rotations, ResNet-18-FPN
  (width 64, FPN 256) on each, the reference head whose last two 13x63 convs act in the rotated frame
  (rows across the jaw, columns along the closing axis: the finger footprint), outputs rotated back and
  cropped. All 16 rotations run as one batch (the reference runs 16 batch-1 forwards, §14).
* ``GPNFast``: the CPU default. A narrow ResNet-18-FPN on the unpadded, unrotated input predicts all
  orientations at once (8 channels, duplicated to i and i + 8), refined at stride 2 and bilinearly
  upsampled. It has to learn orientation from data instead of getting it from rotation, which is what
  makes it ~16x cheaper; see ``GPNFast`` for the measured cost.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import torch
import torch.nn.functional as F
from torch import Tensor, nn

from more.learning.backbone import NormKind, ResNetFPN, init_weights, is_channels_last
from more.world.grasp import N_ORIENTATIONS
from more.world.observation import Observation

COLOR_MEAN = (0.0241, 0.0213, 0.0165)
"""Per-channel mean of RGB / 255 (docs/REFERENCE.md §7)."""
COLOR_STD = (0.1122, 0.0988, 0.0819)
"""Per-channel std of RGB / 255 (docs/REFERENCE.md §7)."""
HEIGHT_MEAN = 0.0019
"""Height mean, metres (docs/REFERENCE.md §7)."""
HEIGHT_STD = 0.0091
"""Height std, metres (docs/REFERENCE.md §7)."""

RAW_ZERO = tuple(-m / s for m, s in zip((*COLOR_MEAN, HEIGHT_MEAN), (*COLOR_STD, HEIGHT_STD), strict=True))
"""Normalised value of a raw zero (black colour, height 0) in each of ``gpn_input``'s 4 channels: what
the reference's zero padding before normalisation becomes."""


def gpn_input(obs: Observation) -> Tensor:
    """Network input of one observation: ``Tensor[4, H, W]`` float32.

    Channels 0-2: ``(color / 255 - COLOR_MEAN) / COLOR_STD``; channel 3: ``(height - HEIGHT_MEAN) /
    HEIGHT_STD`` with height in metres above the table (docs/REFERENCE.md §7). No padding: ``GPNPaper``
    pads internally (with ``RAW_ZERO``, i.e. the reference's zero padding before normalisation).
    """
    color = torch.from_numpy(np.ascontiguousarray(obs.color)).to(torch.float32).permute(2, 0, 1) / 255.0
    mean = torch.tensor(COLOR_MEAN, dtype=torch.float32).view(3, 1, 1)
    std = torch.tensor(COLOR_STD, dtype=torch.float32).view(3, 1, 1)
    color = (color - mean) / std
    height = torch.from_numpy(np.asarray(obs.height, dtype=np.float32))
    height = ((height - HEIGHT_MEAN) / HEIGHT_STD).unsqueeze(0)
    return torch.cat([color, height], dim=0)


def orientation_angles(n_orientations: int = N_ORIENTATIONS) -> Tensor:
    """``Tensor[n]`` image-plane angles of the closing axes, radians: ``i * pi / (n / 2)``."""
    return torch.arange(n_orientations, dtype=torch.float32) * (math.pi / (n_orientations // 2))


def rotate(x: Tensor, angles: Tensor, mode: str = "nearest") -> Tensor:
    """Rotate each image's content about the image centre, counter-clockwise *on screen* by ``angles``
    (OpenCV's positive angle, ``cv2.getRotationMatrix2D(((W-1)/2, (H-1)/2), degrees(angle), 1)``).

    With image-plane angles atan2(d_row, d_col) (rows point down), this maps a direction at angle ``a``
    to angle ``a - angle``: rotating by orientation ``i``'s angle puts its closing axis along +col.
    ``rotate(rotate(x, a), -a)`` undoes it (exactly for multiples of pi/2; up to resampling otherwise).
    Pixels that come from outside the image are 0.

    Args:
        x: ``[N, C, H, W]``.
        angles: ``[N]`` radians.
        mode: ``grid_sample`` interpolation, ``"nearest"`` or ``"bilinear"``.

    Returns:
        ``[N, C, H, W]``.
    """
    n, _, h, w = x.shape
    angles = angles.to(device=x.device, dtype=torch.float32)
    c, s = torch.cos(angles), torch.sin(angles)
    zero = torch.zeros_like(c)
    # Output pixel p' (x = col, y = row, relative to the centre) shows input pixel R^-1 p', where the
    # on-screen CCW rotation is R = [[c, s], [-s, c]]; affine_grid works in [-1, 1] coordinates, hence
    # the aspect ratio factors.
    theta = torch.stack(
        [torch.stack([c, -s * (h / w), zero], dim=1), torch.stack([s * (w / h), c, zero], dim=1)], dim=1
    ).to(x.dtype)
    grid = F.affine_grid(theta, [n, x.shape[1], h, w], align_corners=False)
    return F.grid_sample(x, grid, mode=mode, padding_mode="zeros", align_corners=False)


class GPNPaperHead(nn.Module):
    """The reference grasp head (docs/REFERENCE.md §7), acting in the rotated frame.

    ``forward(p2: [N, in_channels, S/4, S/4], size: (S, S)) -> [N, 1, S, S]``. The 13x63 convs span 13
    rows across the jaw and 63 columns along the closing axis (the finger footprint).
    """

    def __init__(
        self,
        in_channels: int = 256,
        channels: Sequence[int] = (128, 64, 32),
        finger_kernel: tuple[int, int] = (13, 63),
    ) -> None:
        super().__init__()
        c1, c2, c3 = channels
        self.block1 = nn.Sequential(
            nn.Conv2d(in_channels, c1, 3, padding=1, bias=False), nn.BatchNorm2d(c1), nn.ReLU(inplace=True),
            nn.Conv2d(c1, c2, 1, bias=False), nn.BatchNorm2d(c2), nn.ReLU(inplace=True),
        )  # fmt: skip
        self.block2 = nn.Sequential(
            nn.Conv2d(c2, c3, 3, padding=1, bias=False), nn.BatchNorm2d(c3), nn.ReLU(inplace=True),
            nn.Conv2d(c3, 1, 1, bias=False), nn.BatchNorm2d(1), nn.ReLU(inplace=True),
        )  # fmt: skip
        kr, kc = finger_kernel
        pad = (kr // 2, kc // 2)
        self.finger = nn.Sequential(
            nn.Conv2d(1, 1, finger_kernel, padding=pad, bias=False), nn.ReLU(inplace=True),
            nn.Conv2d(1, 1, finger_kernel, padding=pad, bias=False), nn.ReLU(inplace=True),
            nn.Conv2d(1, 1, 1, bias=False), nn.ReLU(inplace=True),
            nn.Conv2d(1, 1, 1, bias=False),
        )  # fmt: skip

    def init_finger(self, noise: float = 0.1) -> None:
        """Start the last four 1-channel convs as positive smoothing filters (mean ``1 / (13 * 63)``,
        relative noise ``noise``; 1x1 weights 1). With Kaiming init each of these single-channel convs
        has a random overall sign, and a negative one followed by ReLU zeroes the whole map and its
        gradient (measured: a Kaiming-initialised GPNPaper with seed 0 had no gradient at all); the reference never met
        this because it loads trained weights (§7)."""
        with torch.no_grad():
            for m in self.finger:
                if isinstance(m, nn.Conv2d):
                    fan = m.weight[0, 0].numel()
                    m.weight.copy_((1.0 + noise * torch.randn_like(m.weight)) / fan if fan > 1 else torch.ones(1))

    def forward(self, p2: Tensor, size: tuple[int, int]) -> Tensor:
        y = self.block1(p2)
        y = F.interpolate(y, scale_factor=2.0, mode="nearest")
        y = self.block2(y)
        y = F.interpolate(y, size=size, mode="nearest")
        return self.finger(y)


class GPNPaperNet(nn.Module):
    """Backbone + head of ``GPNPaper`` for one rotated image: ``[N, C, S, S] -> [N, 1, S, S]``."""

    def __init__(self, backbone: ResNetFPN, head: GPNPaperHead) -> None:
        super().__init__()
        self.backbone = backbone
        self.head = head

    def forward(self, x: Tensor) -> Tensor:
        return self.head(self.backbone(x), (x.shape[-2], x.shape[-1]))


class GPNPaper(nn.Module):
    """The paper's GPN (docs/REFERENCE.md §7); meant for a GPU (seconds per state on this CPU).

    Per state: the input is padded to ``padded_size`` (centred; the pad is a raw zero, i.e. the
    reference's "zero-pad, then normalise"), replicated for each orientation ``i`` and rotated
    counter-clockwise on screen by ``i * pi / 8`` (nearest) so that orientation ``i``'s closing axis lies
    along +col, passed through ``net`` (ResNet-18-FPN P2 + ``GPNPaperHead``) as one batch of
    ``B * 16``, rotated back (nearest) and cropped to ``H x W``. Rotation is about the image centre
    (the centre of the original image, since the pad is symmetric); the reference uses OpenCV about
    pixel (160, 160), half a pixel off. Init: Kaiming, except the head's last four single-channel
    convs, which start as positive smoothing filters (``GPNPaperHead.init_finger``) so the ReLU chain is
    alive for from-scratch training.

    Args:
        width, fpn_channels, depth: backbone (64, 256, 18 in the paper).
        head_channels: the head's 128, 64, 32.
        norm: backbone normalisation; ``"frozen"`` is the reference's identity, ``"batch"`` (default)
            our from-scratch choice (see ``more.learning.backbone``).
        padded_size: 320 (a 224 image's corners stay inside the frame under any rotation).
        n_orientations: 16.
        finger_kernel: (13, 63).
        in_channels: 4.
        pad_value: per input channel, the normalised value of the padding; default ``RAW_ZERO``.
        mode: interpolation of both rotations (``"nearest"`` as in the reference).

    ``forward(x: [B, in_channels, H, W]) -> [B, n_orientations, H, W]`` with ``H, W <= padded_size``.
    """

    def __init__(
        self,
        width: int = 64,
        fpn_channels: int = 256,
        head_channels: Sequence[int] = (128, 64, 32),
        depth: int = 18,
        norm: NormKind = "batch",
        padded_size: int = 320,
        n_orientations: int = N_ORIENTATIONS,
        finger_kernel: tuple[int, int] = (13, 63),
        in_channels: int = 4,
        pad_value: Sequence[float] | None = None,
        mode: str = "nearest",
    ) -> None:
        super().__init__()
        backbone = ResNetFPN(depth, width, in_channels, fpn_channels, norm)
        head = GPNPaperHead(fpn_channels, head_channels, finger_kernel)
        init_weights(head)
        head.init_finger()
        self.net: nn.Module = GPNPaperNet(backbone, head)
        self.padded_size = padded_size
        self.n_orientations = n_orientations
        self.mode = mode
        pad = RAW_ZERO if pad_value is None else tuple(pad_value)
        if len(pad) != in_channels:
            raise ValueError(f"pad_value needs {in_channels} values, got {len(pad)}")
        self.register_buffer("pad_value", torch.tensor(pad, dtype=torch.float32).view(1, -1, 1, 1), persistent=False)
        self.register_buffer("angles", orientation_angles(n_orientations), persistent=False)

    def pad(self, x: Tensor) -> tuple[Tensor, int, int]:
        """Centre ``x: [B, C, H, W]`` in a ``[B, C, S, S]`` canvas of ``pad_value``; returns it and the
        (row, col) offset of the original image."""
        b, c, h, w = x.shape
        s = self.padded_size
        if h > s or w > s:
            raise ValueError(f"input {h}x{w} larger than padded_size {s}")
        top, left = (s - h) // 2, (s - w) // 2
        canvas = self.pad_value.to(x.dtype).expand(b, c, s, s).clone(memory_format=torch.contiguous_format)
        canvas[:, :, top : top + h, left : left + w] = x
        return canvas, top, left

    def forward(self, x: Tensor) -> Tensor:
        b, _, h, w = x.shape
        k = self.n_orientations
        padded, top, left = self.pad(x)
        angles = self.angles.repeat(b)  # [B * K], orientation-minor
        rotated = rotate(padded.repeat_interleave(k, dim=0), angles, self.mode)
        if is_channels_last(self.net):
            rotated = rotated.contiguous(memory_format=torch.channels_last)
        q = rotate(self.net(rotated), -angles, self.mode)  # [B * K, 1, S, S], original frame
        return q.view(b, k, self.padded_size, self.padded_size)[:, :, top : top + h, left : left + w]


class GPNFast(nn.Module):
    """CPU grasp network: all orientations from one unrotated forward.

    Architecture (defaults): ResNet-18 (BasicBlock, width 32: layers of 32/64/128/256 channels, batch
    norm) + FPN (64 channels) -> P2 at stride 4; head: conv3x3 64->64, BN, ReLU at stride 4; bilinear
    upsample to stride 2, plus a 1x1 lateral of the stem features (stride 2, width channels), conv3x3
    64->64, BN, ReLU; conv1x1 64->8 (one channel per distinct jaw pose, i and i + 8 share it); bilinear
    upsample to the input size. Output: ``[B, 16, H, W]``, channel ``i`` = channel ``i mod 8`` of the
    predictor (``tie_opposite=True``), otherwise 16 independent channels.

    The receptive field of P2 (through layer 4) spans the whole 224 image, more than the finger
    footprint (+-31 px along the closing axis). The last conv starts near zero (std 0.01) so an
    untrained net predicts ~0 (no grasp) and SmoothL1 training starts from small errors.

    Args:
        width: ResNet layer-1 channels.
        fpn_channels: FPN and head channels.
        depth: 18 or 34.
        out_stride: 2 (stem-refined, default) or 4 (head on P2 only).
        norm: backbone normalisation (``"batch"``).
        in_channels: 4.
        n_orientations: 16.
        tie_opposite: share the scores of i and i + 8 (the jaw is symmetric).

    ``forward(x: [B, in_channels, H, W]) -> [B, n_orientations, H, W]``. After
    ``model.to(memory_format=torch.channels_last)`` the input is converted to channels_last inside
    (1.5x faster here).
    """

    def __init__(
        self,
        width: int = 32,
        fpn_channels: int = 64,
        depth: int = 18,
        out_stride: int = 2,
        norm: NormKind = "batch",
        in_channels: int = 4,
        n_orientations: int = N_ORIENTATIONS,
        tie_opposite: bool = True,
    ) -> None:
        super().__init__()
        if out_stride not in (2, 4):
            raise ValueError(f"out_stride must be 2 or 4, got {out_stride}")
        self.backbone = ResNetFPN(depth, width, in_channels, fpn_channels, norm)
        self.out_stride = out_stride
        self.n_orientations = n_orientations
        self.tie_opposite = tie_opposite
        f = fpn_channels
        self.head4 = nn.Sequential(nn.Conv2d(f, f, 3, padding=1, bias=False), nn.BatchNorm2d(f), nn.ReLU(inplace=True))
        if out_stride == 2:
            self.stem_lateral = nn.Conv2d(width, f, 1)
            self.head2 = nn.Sequential(
                nn.Conv2d(f, f, 3, padding=1, bias=False), nn.BatchNorm2d(f), nn.ReLU(inplace=True)
            )
        n_out = n_orientations // 2 if tie_opposite else n_orientations
        self.predict = nn.Conv2d(f, n_out, 1)
        init_weights(self)
        nn.init.normal_(self.predict.weight, std=0.01)
        nn.init.zeros_(self.predict.bias)

    def forward(self, x: Tensor) -> Tensor:
        if is_channels_last(self):
            x = x.contiguous(memory_format=torch.channels_last)
        stem, p2 = self.backbone.features(x)
        y = self.head4(p2)
        if self.out_stride == 2:
            y = F.interpolate(y, size=stem.shape[-2:], mode="bilinear", align_corners=False)
            y = self.head2(y + self.stem_lateral(stem))
        y = F.interpolate(self.predict(y), size=x.shape[-2:], mode="bilinear", align_corners=False)
        if self.tie_opposite:
            y = torch.cat([y, y], dim=1)
        return y


GPN_MODELS: dict[str, type[nn.Module]] = {"gpn_fast": GPNFast, "gpn_paper": GPNPaper}


def build_gpn(name: str, **kwargs: object) -> nn.Module:
    """``GPNFast`` (``"gpn_fast"``) or ``GPNPaper`` (``"gpn_paper"``), built with ``kwargs``."""
    if name not in GPN_MODELS:
        raise ValueError(f"unknown GPN {name!r}; choose from {sorted(GPN_MODELS)}")
    return GPN_MODELS[name](**kwargs)


def best_grasp(scores: Tensor | np.ndarray, valid: np.ndarray | Tensor | None = None) -> tuple[float, int, int, int]:
    """Best grasp of one state's score map.

    Args:
        scores: ``[16, H, W]`` (orientation, row, col), e.g. ``model(x)[0]``.
        valid: optional bool mask, ``[H, W]`` (same for every orientation) or ``[16, H, W]``; only
            ``True`` entries are candidates (e.g. the target mask, or the analytic post-checks).

    Returns:
        ``(score, row, col, i)`` of the maximum over valid entries; ties go to the first in (i, row,
        col) order. With no valid entry: ``(0.0, 0, 0, 0)``, the score of an invisible target
        (as ``AnalyticGrasp`` and the reference, which zero the Q map outside the target).
    """
    q = scores.detach().float().cpu().numpy() if isinstance(scores, Tensor) else np.asarray(scores, dtype=np.float32)
    if q.ndim != 3:
        raise ValueError(f"scores must be [orientations, H, W], got shape {q.shape}")
    if valid is not None:
        v = valid.detach().cpu().numpy() if isinstance(valid, Tensor) else np.asarray(valid)
        v = np.broadcast_to(v.astype(bool), q.shape)
        if not v.any():
            return 0.0, 0, 0, 0
        q = np.where(v, q, -np.inf)
    k = int(np.argmax(q))
    i, row, col = np.unravel_index(k, q.shape)
    return float(q[i, row, col]), int(row), int(col), int(i)


__all__ = [
    "COLOR_MEAN",
    "COLOR_STD",
    "GPN_MODELS",
    "GPNFast",
    "GPNPaper",
    "GPNPaperHead",
    "GPNPaperNet",
    "HEIGHT_MEAN",
    "HEIGHT_STD",
    "RAW_ZERO",
    "best_grasp",
    "build_gpn",
    "gpn_input",
    "orientation_angles",
    "rotate",
]
