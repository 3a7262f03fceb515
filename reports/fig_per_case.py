"""The paper's two per-case figures: actions per case and time per case for every method of a table
(grouped bars, one group per case; an unsolved case has no actions bar and is marked x)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from more.evaluation.metrics import per_case
from more.evaluation.results import RunDir
from reports.plotting import colour, plt, save


def draw(runs: Sequence[RunDir], column: str, ylabel: str, title: str, out: Path) -> Path:
    """``column`` of ``more.evaluation.metrics.per_case`` (``actions`` or ``time_s``) per case and method."""
    tables = {r.label: per_case(r.episodes()) for r in runs}
    cases = sorted(set().union(*(t.index for t in tables.values())))
    x = np.arange(len(cases))
    width = 0.8 / max(len(tables), 1)
    fig, ax = plt.subplots(figsize=(max(6.0, 0.45 * len(cases) + 2), 3.6))
    for k, (label, t) in enumerate(tables.items()):
        values = [t[column].get(c, math.nan) for c in cases]
        pos = x + (k - (len(tables) - 1) / 2) * width
        ax.bar(pos, values, width, label=label, color=colour(label))
        missing = [p for p, v in zip(pos, values, strict=True) if math.isnan(v)]
        ax.plot(missing, [0] * len(missing), "x", color=colour(label), markersize=7)
    ax.set_xticks(x, cases, rotation=60, ha="right", fontsize=8)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    return save(fig, out)
