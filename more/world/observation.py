"""Top-down observation of the workspace: the images every planner, sampler and network reads."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Observation:
    """Top-down images over the workspace grid (``Workspace.shape`` = 224x224, row = world x,
    column = world y, 2 mm per pixel; docs/REFERENCE.md §0 and §4).

    Attributes:
        color: ``[H, W, 3]`` uint8 RGB; bare table is black (0, 0, 0).
        height: ``[H, W]`` float32, metres above the table surface; 0 where nothing is.
        seg: ``[H, W]`` int32 object label: 0 = no object, ``k + 1`` = the case's k-th object (file
            order), so the target is label 1.
        target_label: label of the target in ``seg`` (1 unless a switch made another object the target).
    """

    color: np.ndarray
    height: np.ndarray
    seg: np.ndarray
    target_label: int = 1

    @property
    def target_mask(self) -> np.ndarray:
        """``[H, W]`` bool, pixels of the target object."""
        return self.seg == self.target_label

    @property
    def object_mask(self) -> np.ndarray:
        """``[H, W]`` bool, pixels of any object (target included)."""
        return self.seg > 0

    @property
    def shape(self) -> tuple[int, int]:
        return self.seg.shape  # type: ignore[return-value]

    def relabelled_mask(self) -> np.ndarray:
        """``[H, W]`` uint8 PPN label image (docs/REFERENCE.md §4): target 255, the other objects 50, 60,
        70, ... in increasing label order, background 0."""
        out = np.zeros(self.seg.shape, dtype=np.uint8)
        value = 50
        for label in np.unique(self.seg):
            if label == 0:
                continue
            if label == self.target_label:
                out[self.seg == label] = 255
            else:
                out[self.seg == label] = min(value, 250)
                value += 10
        return out
