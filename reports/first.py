"""``make demo``'s short report: MORE-10, MCTS-10 and the PPN on the first few generated hard cases,
played with the shipped networks (``models/``), next to the paper's rows, and what to do next.

    python -m reports.first runs/manual/first      # -> runs/manual/first/REPORT.md, printed too
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from pathlib import Path

from more.evaluation.results import find_runs
from more.infra.atomic import write_text
from reports import paper
from reports.tables import markdown, results_table

QUOTED = {"MORE-10 (ablation text)": (*paper.ABLATION_TEXT["MORE-10"], None, None),
          "MCTS-10 (ablation text)": (*paper.ABLATION_TEXT["MCTS-10"], None, None),
          "PPN (Table I)": paper.TABLE_I["PPN"]}
"""The paper's rows at the demo's budgets: its ablation text gives MORE-10 and MCTS-10 on the 22 hard
cases (actions, seconds), Table I the PPN."""


def first_report(folder: Path) -> str:
    """The report's text, from ``folder``/hard (the evaluations) and ``folder``/demo (the recordings)."""
    runs = find_runs(folder / "hard")
    if not runs:
        raise FileNotFoundError(f"{folder / 'hard'}: no evaluation folder (<planner>-<budget>) in it")
    table = markdown(results_table(runs, QUOTED))
    n = max(int(r.summary()["cases"]) for r in runs)
    recordings = sorted(p.as_posix() for p in (folder / "demo").glob("*/episode-000.rrd"))
    view = "\n".join(f"    make view RRD={r}" for r in recordings) or "    (no recording found)"
    return (f"# A first result: {n} generated hard cases, the shipped networks\n\n"
            f"Made by `make demo` (no training: `models/` holds the default profile's networks, the ones "
            f"`dvc.lock` names). Our rows are the first {n} of the generated hard suite (22 cases; the "
            f"paper's own hard cases are not shipped); the paper's are its 22 hard cases on a GPU machine.\n\n"
            f"{table}\n"
            f"Look at the two recorded episodes (MORE and MCTS, the first generated hard case):\n\n{view}\n\n"
            f"(`make view-web RRD=...` on a machine without a display.) Everything from nothing, every table "
            f"and figure of the paper: `make repro` (reports/out/REPORT.md).\n")


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.first", description=__doc__.splitlines()[0])
    ap.add_argument("folder", type=Path, help="make demo's output folder (runs/manual/first)")
    args = ap.parse_args(argv)
    text = first_report(args.folder)
    write_text(args.folder / "REPORT.md", text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
