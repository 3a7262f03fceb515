"""Matplotlib set-up shared by the figure scripts: headless backend, one save routine."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from more.infra.atomic import atomic_write  # noqa: E402

COLOURS = {"MORE": "tab:red", "MCTS": "tab:blue", "PPN": "tab:green"}


def colour(label: str) -> str:
    """A method's colour from its label's prefix (``MORE-50`` -> red)."""
    return COLOURS.get(label.split("-")[0], "tab:gray")


def save(fig, out: Path, dpi: int = 90) -> Path:
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda tmp: fig.savefig(tmp, dpi=dpi, format=out.suffix.lstrip(".") or "png"))
    plt.close(fig)
    return out


__all__ = ["plt", "colour", "save"]
