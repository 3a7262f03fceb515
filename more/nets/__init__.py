"""Neural networks: the ResNet-FPN backbone, the grasp proposal networks (GPN) and the push
prediction networks (PPN)."""

from more.nets.backbone import RESNET_LAYERS, BasicBlock, FPNTopDown, NormKind, ResNet, ResNetFPN, count_parameters
from more.nets.gpn import (
    GPN_MODELS,
    GPNFast,
    GPNPaper,
    best_grasp,
    build_gpn,
    gpn_input,
    orientation_angles,
    rotate,
)
from more.nets.ppn import PPN_MODELS, PPNFast, PPNPaper, build_ppn

__all__ = [
    "GPN_MODELS",
    "RESNET_LAYERS",
    "BasicBlock",
    "FPNTopDown",
    "GPNFast",
    "GPNPaper",
    "PPN_MODELS",
    "PPNFast",
    "PPNPaper",
    "NormKind",
    "ResNet",
    "ResNetFPN",
    "best_grasp",
    "build_gpn",
    "build_ppn",
    "count_parameters",
    "gpn_input",
    "orientation_angles",
    "rotate",
]
