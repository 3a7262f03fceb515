"""Push prediction networks (PPN): the value of pushing from each pixel towards +column.

Both models share one interface::

    model(x: Tensor[B, 2, s, s]) -> Tensor[B, 1, 320, 320]

``x`` is ``more.learning.ppn.labels.ppn_input`` at ``s = model.input_size`` (target mask, object label image,
both in [0, 1], in the push's frame: padded to 320 and rotated so the push points right). The output is
in the same frame at 320 x 320, unclipped (docs/REFERENCE.md §10 and §13.14); a push's value is the max
over the 7x7 window at its rotated start pixel (``more.learning.ppn.labels.read_values``).

* ``PPNPaper``: the reference design (§10), for GPU use: ResNet-34-FPN P2 (width 64, FPN 256) at 320,
  head conv3x3 256->256 and 256->128 without padding (80 -> 76), BN, ReLU; bilinear (align corners)
  to 160; conv1x1 128->32, BN, ReLU; bilinear to 320; conv1x1 32->1; no biases.
* ``PPNFast``: the CPU default. The same shape of network at half the resolution (input 160, 4 mm per
  pixel) and a narrow trunk: ResNet-18 (width 16) + FPN (24) -> P2 at 40 x 40; conv3x3 24->24, BN,
  ReLU; conv1x1 24->1; bilinear to 320. ~40 ms for the ~22 candidates of a state on this 2-core CPU
  (``ppn_state_ms``), against ~5 s for ``PPNPaper``.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from more.learning.backbone import NormKind, ResNetFPN, init_weights, is_channels_last

OUTPUT_SIZE = 320
"""Side of every PPN output (the padded push frame)."""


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


class PPNFast(nn.Module):
    """CPU push network (see the module docstring).

    Args:
        width: ResNet layer-1 channels (16). fpn_channels: FPN and head channels (24).
        depth: 18 or 34. norm: backbone normalisation. input_size: side of the input (160).

    The last conv starts near zero (std 0.01, bias 0), so an untrained net predicts ~0 everywhere,
    which the weighted SmoothL1 loss (mostly zero targets) starts close to.
    """

    def __init__(self, width: int = 16, fpn_channels: int = 24, depth: int = 18, norm: NormKind = "batch",
                 input_size: int = 160) -> None:
        super().__init__()
        self.input_size = int(input_size)
        self.backbone = ResNetFPN(depth, width, 2, fpn_channels, norm)
        f = fpn_channels
        self.head = nn.Sequential(nn.Conv2d(f, f, 3, padding=1, bias=False), nn.BatchNorm2d(f), nn.ReLU(inplace=True))
        self.predict = nn.Conv2d(f, 1, 1)
        init_weights(self.head)
        nn.init.normal_(self.predict.weight, std=0.01)
        nn.init.zeros_(self.predict.bias)

    def forward(self, x: Tensor) -> Tensor:
        return F.interpolate(self.forward_coarse(x), size=(OUTPUT_SIZE, OUTPUT_SIZE), mode="bilinear",
                             align_corners=False)

    def forward_coarse(self, x: Tensor) -> Tensor:
        """``[n, 1, s/4, s/4]``: the map ``forward`` upsamples bilinearly to 320. Inference reads its
        values at a few pixels from this directly (``more.learning.ppn.prior``), sparing the upsampling."""
        if is_channels_last(self):
            x = x.contiguous(memory_format=torch.channels_last)
        return self.predict(self.head(self.backbone(x)))


PPN_MODELS: dict[str, type[nn.Module]] = {"ppn_fast": PPNFast, "ppn_paper": PPNPaper}


def build_ppn(name: str, **kwargs: object) -> nn.Module:
    """``PPNFast`` (``"ppn_fast"``) or ``PPNPaper`` (``"ppn_paper"``), built with ``kwargs``."""
    if name not in PPN_MODELS:
        raise ValueError(f"unknown PPN {name!r}; choose from {sorted(PPN_MODELS)}")
    return PPN_MODELS[name](**kwargs)


__all__ = ["OUTPUT_SIZE", "PPN_MODELS", "PPNFast", "PPNPaper", "PPNPaperHead", "build_ppn"]
