"""The ablation figure (paper Fig. "bar-num-time"): actions and time per case against the search
budget, for MCTS, MORE with PPNs trained on each data fraction, MORE at other depths, and both under
other grasp evaluators."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from reports.plotting import plt, save


def series_label(row, main: tuple[str, str] | None = None) -> str:
    """A row's series; the grasp evaluators are named when they are not the ``main`` ones."""
    grasp = (getattr(row, "execution_grasp", None), getattr(row, "planning_grasp", None))
    other = f", grasp {grasp[0]}/{grasp[1]}" if main is not None and grasp != main else ""
    if row.method == "MCTS":
        return f"MCTS{other.replace(', ', ' (', 1) + ')' if other else ''}"
    data = "all data" if row.data_fraction == 1 else f"{row.data_fraction:g} of the data"
    n = "" if math.isnan(row.train_records) else f", {int(row.train_records)} records"
    depth = "" if row.depth == 2 else f", depth {int(row.depth)}"
    return f"MORE ({data}{n}{depth}{other})"


def draw(table: pd.DataFrame, out: Path, title: str) -> Path:
    main = None
    if "execution_grasp" in table:  # the main evaluation's: the most common pair
        main = tuple(table.groupby(["execution_grasp", "planning_grasp"]).size().idxmax())
    table = table.assign(series=[series_label(r, main) for r in table.itertuples()])
    budgets = sorted(table["budget"].unique())
    series = list(dict.fromkeys(table["series"]))
    width = 0.8 / max(len(series), 1)
    cmap = plt.get_cmap("tab10")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8))
    for ax, (col, ylabel) in zip(axes, [("actions_per_case", "actions per case"), ("time_s", "time per case (s)")],
                                 strict=True):
        for k, name in enumerate(series):
            part = table[table["series"] == name].set_index("budget")
            values = [part[col].get(b, math.nan) for b in budgets]
            ax.bar(np.arange(len(budgets)) + (k - (len(series) - 1) / 2) * width, values, width, label=name,
                   color="tab:blue" if name == "MCTS" else cmap(k + 1), alpha=0.5 if "grasp" in name else 1.0)
        ax.set_xticks(np.arange(len(budgets)), [f"budget {b}" for b in budgets])
        ax.set_ylabel(ylabel)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, out)
