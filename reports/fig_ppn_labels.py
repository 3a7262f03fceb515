"""Figure: one PPN training record, its input pair and its label and weight maps in the push frame.

    python -m reports.fig_ppn_labels [--data runs/push_data] [--out reports/out/ppn_labels.png] [--record K]

By default the record with the highest label among the root children of the first shard with a tree
whose label patch survives the collision and thin-air rules. The label and weight panels are zoomed
to 120 px around the push start so the 3x3 patch is visible.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

from more.learning.ppn.labels import PushGeometry, label_maps, ppn_input, start_in_push_frame  # noqa: E402
from more.learning.ppn.store import iter_shards  # noqa: E402
from reports.plotting import save  # noqa: E402

log = logging.getLogger(__name__)


def draw(data: Path, out: Path, record: int | None = None) -> Path:
    shard = next(s for s in iter_shards(data) if len(s.records))
    rows = shard.records
    k = _pick(shard) if record is None else record
    r = rows.iloc[k]
    push = _geometry(r)
    p = int(r.parent)
    x = ppn_input(shard.target[p], shard.objects[p], [push])[0]
    target, weight = label_maps(shard.objects[p], push, float(r.label), int(r.visits))
    sr, sc = start_in_push_frame(push)
    r0, c0 = int(max(sr - 60, 0)), int(max(sc - 60, 0))
    zoom = (slice(r0, r0 + 120), slice(c0, c0 + 120))
    fig, ax = plt.subplots(1, 4, figsize=(16, 4.4))
    panels = [(x[0], "input 0: target mask", {"cmap": "gray"}),
              (x[1], "input 1: object label image", {"cmap": "gray"}),
              (target[zoom], f"label map, zoomed (patch = {float(r.label):.2f})",
               {"cmap": "jet", "vmin": 0, "vmax": 1.2}),
              (np.where(weight > 0, weight, np.nan)[zoom], f"weight map, zoomed (N = {int(r.visits)}; log)",
               {"cmap": "viridis", "norm": LogNorm(1e-4, 50)})]
    for i, (a, (img, title, kw)) in enumerate(zip(ax, panels, strict=True)):
        im = a.imshow(img, **kw)
        y, x0 = (sr, sc) if i < 2 else (sr - r0, sc - c0)
        a.arrow(x0, y, 40, 0, color="red" if i < 2 else "white", width=1.0, head_width=6, length_includes_head=True)
        a.set_title(title)
        a.set_xticks([])
        a.set_yticks([])
        if i >= 2:
            fig.colorbar(im, ax=a, fraction=0.046)
    fig.suptitle(f"{shard.name}, record {k}: push ({push.r0},{push.c0})->({push.r1},{push.c1}) in its push frame "
                 "(padded to 320, rotated so it points right)")
    fig.tight_layout()
    return save(fig, out)


def _geometry(r) -> PushGeometry:
    return PushGeometry(int(r.r0), int(r.c0), int(r.r1), int(r.c1))


def _pick(shard) -> int:
    rows = shard.records
    for k in rows[rows["depth"] == 0].sort_values("label", ascending=False, kind="stable").index:
        r = rows.loc[k]
        _, weight = label_maps(shard.objects[int(r.parent)], _geometry(r), float(r.label), int(r.visits))
        if weight.max() >= 1:  # the patch survived
            return int(k)
    return int(rows.index[0])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="python -m reports.fig_ppn_labels", description=__doc__.splitlines()[0])
    ap.add_argument("--data", type=Path, default=Path("runs/push_data"))
    ap.add_argument("--out", type=Path, default=Path("reports/out/ppn_labels.png"))
    ap.add_argument("--record", type=int, default=None)
    args = ap.parse_args(argv)
    logging.basicConfig(format="%(message)s", level=logging.INFO, stream=sys.stdout)  # a CLI: the figure's path
    log.info("%s", draw(args.data, args.out, args.record))


if __name__ == "__main__":
    main()
