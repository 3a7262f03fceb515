"""ResNet (BasicBlock) + FPN backbone returning P2 (stride 4): the trunk of the GPN (docs/REFERENCE.md §7,
ResNet-18, 4 input channels) and of the PPN (§10, ResNet-34, 2 input channels).

Differences from the reference's torchvision ``resnet_fpn_backbone`` (all deliberate):

* **Normalisation.** The reference builds the backbone with ``FrozenBatchNorm2d``. That helper exists to
  fine-tune ImageNet weights with small batches; with the from-scratch weights MORE actually trains
  the frozen statistics stay (mean 0, var 1, weight 1, bias 0), so the backbone has *no*
  normalisation at all (docs/REFERENCE.md §13.15). ``norm="frozen"`` reproduces that (an identity).
  The default here is ``norm="batch"`` (trainable ``nn.BatchNorm2d``): we train from scratch on a
  few thousand labelled pixels, and an un-normalised residual trunk with Kaiming init grows its
  activations by ~sqrt(2) per block and trains slowly and erratically with SGD, which is a
  from-scratch artefact of the reference, not part of the method.
* **FPN outputs.** torchvision's FPN also computes P3-P5 (3x3 output convs) and a max-pool level. The
  heads read P2 only, and those extra outputs do not influence P2, so only P2's 3x3 output conv is
  built. The top-down pathway (laterals of C2-C5, nearest upsampling, sums) is the same.
* **Init.** Kaiming-normal (fan-out, ReLU) for every conv, zero biases; norm weight 1, bias 0.

Works with ``channels_last``: ``model.to(memory_format=torch.channels_last)`` with inputs converted by
``x.contiguous(memory_format=torch.channels_last)`` gives the same numbers as contiguous tensors.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import torch
import torch.nn.functional as F
from torch import Tensor, nn

NormKind = Literal["batch", "frozen"]

RESNET_LAYERS: dict[int, tuple[int, int, int, int]] = {18: (2, 2, 2, 2), 34: (3, 4, 6, 3)}
"""BasicBlock counts of layers 1-4 per ResNet depth."""


def make_norm(kind: NormKind, channels: int) -> nn.Module:
    """Backbone normalisation: ``"batch"`` -> ``nn.BatchNorm2d(channels)``; ``"frozen"`` -> identity (the
    reference's ``FrozenBatchNorm2d`` at its from-scratch statistics, see the module docstring)."""
    if kind == "batch":
        return nn.BatchNorm2d(channels)
    if kind == "frozen":
        return nn.Identity()
    raise ValueError(f"norm must be 'batch' or 'frozen', got {kind!r}")


def init_weights(module: nn.Module) -> None:
    """Kaiming-normal (fan-out, ReLU) convs with zero bias; batch-norm weight 1, bias 0. In place."""
    for m in module.modules():
        if isinstance(m, nn.Conv2d):
            nn.init.kaiming_normal_(m.weight, mode="fan_out", nonlinearity="relu")
            if m.bias is not None:
                nn.init.zeros_(m.bias)
        elif isinstance(m, nn.BatchNorm2d | nn.GroupNorm):
            nn.init.ones_(m.weight)
            nn.init.zeros_(m.bias)


class BasicBlock(nn.Module):
    """Two 3x3 convs with a residual connection (ResNet-18/34 block).

    ``[B, in_channels, H, W] -> [B, channels, ceil(H / stride), ceil(W / stride)]``.
    """

    def __init__(self, in_channels: int, channels: int, stride: int = 1, norm: NormKind = "batch") -> None:
        super().__init__()
        self.conv1 = nn.Conv2d(in_channels, channels, 3, stride=stride, padding=1, bias=False)
        self.bn1 = make_norm(norm, channels)
        self.conv2 = nn.Conv2d(channels, channels, 3, padding=1, bias=False)
        self.bn2 = make_norm(norm, channels)
        self.downsample: nn.Module = nn.Identity()
        if stride != 1 or in_channels != channels:
            self.downsample = nn.Sequential(
                nn.Conv2d(in_channels, channels, 1, stride=stride, bias=False), make_norm(norm, channels)
            )

    def forward(self, x: Tensor) -> Tensor:
        out = F.relu(self.bn1(self.conv1(x)))
        out = self.bn2(self.conv2(out))
        return F.relu(out + self.downsample(x))


class ResNet(nn.Module):
    """ResNet trunk (BasicBlock) without the classifier.

    Args:
        depth: 18 (blocks 2, 2, 2, 2) or 34 (3, 4, 6, 3).
        width: channels of layer 1 (64 in the paper); layers 2-4 have 2x, 4x, 8x.
        in_channels: input channels (4 for the GPN: RGB + height; 2 for the PPN).
        norm: backbone normalisation, see ``make_norm``.

    ``forward(x: [B, in_channels, H, W])`` returns ``[stem, c2, c3, c4, c5]``:
    ``stem`` ``[B, width, H/2, W/2]`` (after the 7x7 stride-2 conv, norm and ReLU, before the max
    pool), ``c2`` ``[B, width, H/4, W/4]``, ``c3`` ``[B, 2 width, H/8, W/8]``, ``c4`` ``[B, 4 width, H/16,
    W/16]``, ``c5`` ``[B, 8 width, H/32, W/32]`` (divisions rounded up).
    """

    def __init__(self, depth: int = 18, width: int = 64, in_channels: int = 3, norm: NormKind = "batch") -> None:
        super().__init__()
        if depth not in RESNET_LAYERS:
            raise ValueError(f"depth must be one of {sorted(RESNET_LAYERS)}, got {depth}")
        self.channels = (width, 2 * width, 4 * width, 8 * width)
        self.conv1 = nn.Conv2d(in_channels, width, 7, stride=2, padding=3, bias=False)
        self.bn1 = make_norm(norm, width)
        self.maxpool = nn.MaxPool2d(3, stride=2, padding=1)
        layers: list[nn.Module] = []
        prev = width
        for k, (n_blocks, ch) in enumerate(zip(RESNET_LAYERS[depth], self.channels, strict=True)):
            stride = 1 if k == 0 else 2
            blocks = [BasicBlock(prev, ch, stride, norm)] + [BasicBlock(ch, ch, 1, norm) for _ in range(n_blocks - 1)]
            layers.append(nn.Sequential(*blocks))
            prev = ch
        self.layer1, self.layer2, self.layer3, self.layer4 = layers

    def forward(self, x: Tensor) -> list[Tensor]:
        stem = F.relu(self.bn1(self.conv1(x)))
        c2 = self.layer1(self.maxpool(stem))
        c3 = self.layer2(c2)
        c4 = self.layer3(c3)
        c5 = self.layer4(c4)
        return [stem, c2, c3, c4, c5]


class FPNTopDown(nn.Module):
    """Feature pyramid top-down pathway that outputs only its finest level.

    Laterals: a 1x1 conv (with bias) per input level to ``out_channels``; from the coarsest level down,
    each merged map is nearest-upsampled to the next level's size and added to its lateral; the finest
    merged map goes through a 3x3 conv (with bias).

    ``forward([f_0 (finest), ..., f_n (coarsest)])`` with ``f_k: [B, in_channels[k], H_k, W_k]`` returns
    ``[B, out_channels, H_0, W_0]``.
    """

    def __init__(self, in_channels: Sequence[int], out_channels: int) -> None:
        super().__init__()
        self.lateral = nn.ModuleList(nn.Conv2d(c, out_channels, 1) for c in in_channels)
        self.output = nn.Conv2d(out_channels, out_channels, 3, padding=1)

    def forward(self, features: Sequence[Tensor]) -> Tensor:
        merged = self.lateral[-1](features[-1])
        for k in range(len(features) - 2, -1, -1):
            lateral = self.lateral[k](features[k])
            merged = lateral + F.interpolate(merged, size=lateral.shape[-2:], mode="nearest")
        return self.output(merged)


class ResNetFPN(nn.Module):
    """ResNet trunk + FPN over layers 1-4, returning P2.

    Args:
        depth: 18 or 34.
        width: ResNet layer-1 channels (64 paper; 16-32 for CPU).
        in_channels: input channels.
        fpn_channels: FPN channels (256 paper).
        norm: backbone normalisation (``"batch"`` default, ``"frozen"`` = reference identity).

    ``forward(x: [B, in_channels, H, W]) -> [B, fpn_channels, ceil(H/4), ceil(W/4)]`` (P2, stride 4).
    ``features(x)`` returns ``(stem, p2)`` with ``stem: [B, width, ceil(H/2), ceil(W/2)]`` as well, for
    heads that refine at stride 2.
    """

    def __init__(
        self,
        depth: int = 18,
        width: int = 64,
        in_channels: int = 3,
        fpn_channels: int = 256,
        norm: NormKind = "batch",
    ) -> None:
        super().__init__()
        self.body = ResNet(depth, width, in_channels, norm)
        self.fpn = FPNTopDown(self.body.channels, fpn_channels)
        self.width = width
        self.fpn_channels = fpn_channels
        init_weights(self)

    def features(self, x: Tensor) -> tuple[Tensor, Tensor]:
        stem, *levels = self.body(x)
        return stem, self.fpn(levels)

    def forward(self, x: Tensor) -> Tensor:
        return self.features(x)[1]


def count_parameters(module: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in module.parameters() if p.requires_grad)


__all__ = [
    "RESNET_LAYERS",
    "BasicBlock",
    "FPNTopDown",
    "NormKind",
    "ResNet",
    "ResNetFPN",
    "count_parameters",
    "init_weights",
    "make_norm",
]


def fuse_batchnorm(module: nn.Module) -> nn.Module:
    """Fold every BatchNorm that directly follows a conv into the conv's weights and bias, for
    inference (eval mode, in place): ``convK``/``bnK`` attribute pairs and consecutive (Conv2d,
    BatchNorm2d) entries of a Sequential. The outputs are unchanged up to float rounding; at this
    network's narrow widths the separate BN passes are a large share of a CPU forward."""
    from torch.nn.utils.fusion import fuse_conv_bn_eval  # noqa: PLC0415

    if module.training:
        raise ValueError("fuse_batchnorm is for eval-mode networks")
    for parent in list(module.modules()):
        children = dict(parent.named_children())
        if isinstance(parent, nn.Sequential):
            names = list(children)
            pairs = [(a, b) for a, b in zip(names, names[1:], strict=False)]
        else:
            pairs = [(n, "bn" + n.removeprefix("conv")) for n in children if n.startswith("conv")]
        for conv_name, bn_name in pairs:
            conv, bn = children.get(conv_name), children.get(bn_name)
            if isinstance(conv, nn.Conv2d) and isinstance(bn, nn.BatchNorm2d):
                setattr(parent, conv_name, fuse_conv_bn_eval(conv, bn))
                setattr(parent, bn_name, nn.Identity())
    return module


def is_channels_last(module: nn.Module) -> bool:
    """Whether ``module`` was converted with ``.to(memory_format=torch.channels_last)``, judged by its
    first conv with a kernel larger than 1x1 (a 1x1 kernel's layout is ambiguous)."""
    for m in module.modules():
        if isinstance(m, nn.Conv2d) and m.weight.shape[-2:] != (1, 1) and m.weight.shape[1] > 1:
            return m.weight.is_contiguous(memory_format=torch.channels_last) and not m.weight.is_contiguous()
    return False
