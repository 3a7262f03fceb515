"""Neural networks: the ResNet-FPN backbone and the grasp proposal networks (GPN)."""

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

__all__ = [
    "GPN_MODELS",
    "RESNET_LAYERS",
    "BasicBlock",
    "FPNTopDown",
    "GPNFast",
    "GPNPaper",
    "NormKind",
    "ResNet",
    "ResNetFPN",
    "best_grasp",
    "build_gpn",
    "count_parameters",
    "gpn_input",
    "orientation_angles",
    "rotate",
]
