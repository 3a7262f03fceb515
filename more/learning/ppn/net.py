"""Push prediction networks (PPN): the value of a push from its start pixel, as the search's prior.

Two designs, told apart by ``frame``:

* ``PPNState`` (``frame = "state"``), the CPU default: **one forward per state**. Input ``[B, 2, s, s]``,
  the state's target mask and object label image in the world frame (``more.learning.ppn.labels.
  state_input``); output ``[B, K, s/4, s/4]``, channel k the value of pushing from each pixel in the
  image-plane direction 2 pi k / K (atan2(d_row, d_col)). A push's value is read at its start pixel
  from the map upsampled bilinearly to 224 x 224, interpolated linearly between the two nearest
  direction channels, as the max over the 7 x 7 window (``more.learning.ppn.prior.direction_values``).
  ResNet-18 (width 16) + FPN (32) -> P2, conv3x3, BN, ReLU, conv1x1 -> K = 16. Its cost does not grow
  with the number of candidates (``ppn_state_ms``).
* ``PPNPaper`` (``frame = "push"``), the reference design (docs/REFERENCE.md §10), for GPU use: one
  input per candidate, the state rotated into that push's frame so it points right, ResNet-34-FPN P2
  (width 64, FPN 256) at 320, head conv3x3 256->256 and 256->128 without padding (80 -> 76), BN,
  ReLU; bilinear (align corners) to 160; conv1x1 128->32, BN, ReLU; bilinear to 320; conv1x1 32->1;
  no biases. ``model(x: [B, 2, 320, 320]) -> [B, 1, 320, 320]``, unclipped (§13.14).

Both are trained on the labels of §10 (``more.learning.ppn.labels``): in the push frame for
``PPNPaper``, carried back into the world frame for ``PPNState``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from more.learning.backbone import NormKind, ResNetFPN, init_weights, is_channels_last

OUTPUT_SIZE = 320
"""Side of ``PPNPaper``'s output (the padded push frame)."""


class PPNPaperHead(nn.Module):
    """The reference push head (docs/REFERENCE.md §10): ``[N, in, S/4, S/4] -> [N, 1, S, S]``."""

    def __init__(self, in_channels: int = 256, channels: tuple[int, int, int] = (256, 128, 32)) -> None:
        super().__init__()
        c1, c2, c3 = channels
        self.block1 = nn.Sequential(
            nn.Conv2d(in_channels, c1, 3, bias=False), nn.BatchNorm2d(c1), nn.ReLU(inplace=True),
            nn.Conv2d(c1, c2, 3, bias=False), nn.BatchNorm2d(c2), nn.ReLU(inplace=True),
        )  # fmt: skip
        self.block2 = nn.Sequential(nn.Conv2d(c2, c3, 1, bias=False), nn.BatchNorm2d(c3), nn.ReLU(inplace=True))
        self.predict = nn.Conv2d(c3, 1, 1, bias=False)

    def forward(self, p2: Tensor, size: int) -> Tensor:
        y = self.block1(p2)  # unpadded: S/4 -> S/4 - 4, stretched back by the upsampling
        y = F.interpolate(y, size=(size // 2, size // 2), mode="bilinear", align_corners=True)
        y = self.block2(y)
        y = F.interpolate(y, size=(size, size), mode="bilinear", align_corners=True)
        return self.predict(y)


class PPNPaper(nn.Module):
    """The paper's PPN (docs/REFERENCE.md §10); seconds per state on this CPU.

    Args:
        depth, width, fpn_channels: backbone (34, 64, 256 in the paper).
        norm: backbone normalisation; ``"frozen"`` is the reference's identity, ``"batch"`` (default)
            our from-scratch choice (``more.learning.backbone``).
        head_channels: 256, 128, 32.
    """

    input_size = OUTPUT_SIZE
    frame = "push"

    def __init__(self, depth: int = 34, width: int = 64, fpn_channels: int = 256, norm: NormKind = "batch",
                 head_channels: tuple[int, int, int] = (256, 128, 32)) -> None:
        super().__init__()
        self.backbone = ResNetFPN(depth, width, 2, fpn_channels, norm)
        self.head = PPNPaperHead(fpn_channels, tuple(head_channels))
        init_weights(self.head)

    def forward(self, x: Tensor) -> Tensor:
        if is_channels_last(self):
            x = x.contiguous(memory_format=torch.channels_last)
        return self.head(self.backbone(x), OUTPUT_SIZE)


class PPNState(nn.Module):
    """The per-state push network (see the module docstring).

    Args:
        width: ResNet layer-1 channels (16). fpn_channels: FPN and head channels (32).
        depth: 18 or 34. norm: backbone normalisation. input_size: side of the input (224: the
            heightmap's own 2 mm pixels). directions: K, the direction channels (16: 22.5 degrees apart).

    The last conv starts near zero (std 0.01, bias 0), so an untrained net predicts ~0 everywhere,
    which the weighted SmoothL1 loss (mostly zero targets) starts close to.
    """

    frame = "state"

    def __init__(self, width: int = 16, fpn_channels: int = 32, depth: int = 18, norm: NormKind = "batch",
                 input_size: int = 224, directions: int = 16) -> None:
        super().__init__()
        self.input_size, self.directions = int(input_size), int(directions)
        self.backbone = ResNetFPN(depth, width, 2, fpn_channels, norm)
        f = fpn_channels
        self.head = nn.Sequential(nn.Conv2d(f, f, 3, padding=1, bias=False), nn.BatchNorm2d(f), nn.ReLU(inplace=True))
        self.predict = nn.Conv2d(f, self.directions, 1)
        init_weights(self.head)
        nn.init.normal_(self.predict.weight, std=0.01)
        nn.init.zeros_(self.predict.bias)

    def forward(self, x: Tensor) -> Tensor:
        if is_channels_last(self):
            x = x.contiguous(memory_format=torch.channels_last)
        return self.predict(self.head(self.backbone(x)))


PPN_MODELS: dict[str, type[nn.Module]] = {"ppn_state": PPNState, "ppn_paper": PPNPaper}


def build_ppn(name: str, **kwargs: object) -> nn.Module:
    """``PPNState`` (``"ppn_state"``) or ``PPNPaper`` (``"ppn_paper"``), built with ``kwargs``."""
    if name not in PPN_MODELS:
        raise ValueError(f"unknown PPN {name!r}; choose from {sorted(PPN_MODELS)}")
    return PPN_MODELS[name](**kwargs)


__all__ = ["OUTPUT_SIZE", "PPN_MODELS", "PPNPaper", "PPNPaperHead", "PPNState", "build_ppn"]
