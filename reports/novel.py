"""Table IV: the robot stage among objects the planner has never seen (issue 31), from the
``novel_eval@*`` runs (``runs/novel/<perception>/<planner>-<budget>/``): each planner planning on the
true shapes (the upper bound), on prisms reconstructed from the frame, and on the six-shape
perception (the baseline that does not know the objects). Every number is recomputed from the runs'
episodes.csv and perception.csv; unsolved cases are counted (``counted_actions``)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from more.evaluation.results import RunDir, find_runs, paired_difference, pick
from more.robot.scene import perception_summary
from reports.tables import _num, results_table, to_markdown

PERCEPTIONS = ("truth", "reconstruct", "library")
"""The planning conditions, in the table's order (conf/perception/<name>.yaml)."""
TARGETS = {"iou_median": 0.85, "height_error_mm_median": 3.0, "centroid_error_mm_median": 5.0}
"""Issue 31's reconstruction targets: median footprint IoU at least, height and pose errors at most."""


def novel_runs(root: Path) -> dict[str, list[RunDir]]:
    """The runs of each perception under ``root`` (``{perception: runs}``, only perceptions with runs)."""
    runs = {p: find_runs(Path(root) / p) for p in PERCEPTIONS}
    return {p: r for p, r in runs.items() if r}


def novel_table(root: Path) -> pd.DataFrame | None:
    """One row per (perception, planner run): Table III's columns (time = planning only) plus the
    perception's median footprint IoU, height error and centroid error over matched objects and frames;
    None without runs."""
    runs = novel_runs(root)
    if not runs:
        return None
    rows = []
    for perception, mine in runs.items():
        table = results_table(mine, {}, time="plan_s")
        for run, row in zip(mine, table.to_dict("records"), strict=True):
            s = _accuracy(run)
            rows.append(dict(perception=perception, **row, iou=s.get("iou_median"),
                             height_mm=s.get("height_error_mm_median"), centroid_mm=s.get("centroid_error_mm_median")))
    return pd.DataFrame(rows)


def _accuracy(run: RunDir) -> dict[str, float]:
    path = run.folder / "perception.csv"
    return perception_summary(pd.read_csv(path).to_dict("records")) if path.is_file() else {}


def novel_markdown(table: pd.DataFrame) -> str:
    """``novel_table`` as a GitHub table."""
    rows = []
    for r in table.itertuples():
        rows.append({"planning on": r.perception, "method": r.method, "counted actions": _num(r.counted, "{:.2f}"),
                     "completion": _num(r.completion, "{:.1%}"), "unsolved cases": str(int(r.unsolved)),
                     "grasp success": _num(r.grasp_success, "{:.1%}"), "planning time": _num(r.time_s, "{:.2f} s"),
                     "footprint IoU": _num(r.iou, "{:.3f}"), "height error": _num(r.height_mm, "{:.2f} mm"),
                     "pose error": _num(r.centroid_mm, "{:.2f} mm"),
                     "cases x trials": f"{int(r.cases)} x {int(r.trials)}"})
    return to_markdown(pd.DataFrame(rows)) + "\n"


def novel_checks(root: Path, planner: str = "more", budget: int = 10) -> list[tuple[str, bool | None, str]]:
    """Issue 31's targets for MORE-``budget``: reconstruction accuracy, completion >= 95 % on the
    reconstructions, counted actions within +0.5 of planning on the true shapes, and fewer than with the
    six-shape perception (paired over cases, unsolved trials charged the action cap); None: a run missing."""
    runs = novel_runs(root)
    mine = {p: pick(r, planner, budget) for p, r in runs.items()}
    rec, truth, lib = mine.get("reconstruct"), mine.get("truth"), mine.get("library")
    label = f"{planner.upper()}-{budget}"
    out: list[tuple[str, bool | None, str]] = []
    if rec is None:
        return [(f"{label} on reconstructions", None, f"no run in {Path(root) / 'reconstruct'}")]
    s = _accuracy(rec)
    if s:
        met = all(s[k] >= v if k == "iou_median" else s[k] <= v for k, v in TARGETS.items())
        out.append(("reconstruction: median IoU >= 0.85, height error <= 3 mm, pose error <= 5 mm", bool(met),
                    f"IoU {s['iou_median']:.3f}, height {s['height_error_mm_median']:.2f} mm, pose "
                    f"{s['centroid_error_mm_median']:.2f} mm over {s['frames']} frames"))
    completion = float(rec.summary()["completion"])
    out.append((f"{label} on reconstructions completes >= 95 %", completion >= 0.95, f"{completion:.1%}"))
    for other, claim, limit in ((truth, "within +0.5 actions of the true shapes", 0.5),
                                (lib, "fewer actions than the six-shape perception", 0.0)):
        if other is None:
            out.append((f"{label} on reconstructions {claim}", None, "run missing"))
            continue
        p = paired_difference(rec, other)
        met = p.mean <= limit if limit else (p.mean < 0 and p.completion_a >= p.completion_b)
        out.append((f"{label} on reconstructions {claim}", bool(met),
                    f"{p.actions_a:.2f} vs {p.actions_b:.2f} counted ({p.mean:+.2f} +- {p.se:.2f} over {p.n} cases); "
                    f"completion {p.completion_a:.1%} vs {p.completion_b:.1%}"))
    return out
