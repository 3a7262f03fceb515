"""The generalisation check on the paper's own arrangements (``make paper-check``): MORE-10 and the
PPN alone on the paper's 63 train cases, which no stage trains on, with the report's networks and
settings. Writes ``reports/paper_train/REPORT.md`` from the runs' episodes.csv:

    python -m reports.paper_check runs/manual/paper_train reports/paper_train
"""

from __future__ import annotations

import sys
from pathlib import Path

from more.evaluation.results import find_runs
from more.infra.atomic import write_text
from reports.tables import markdown, results_table


def unsolved_lines(folder: Path) -> list[str]:
    """One line per run: its unsolved cases and how each ended."""
    lines = []
    for run in find_runs(folder):
        e = run.episodes()
        bad = e[e["completed"] == 0]
        ends = ", ".join(f"{r.case} ({r.reason})" for r in bad.itertuples()) or "none"
        lines.append(f"- {run.label}: unsolved {ends}")
    return lines


def main(runs: str, out: str) -> None:
    folder = Path(runs)
    table = results_table(find_runs(folder), {})
    text = ("# The paper's 63 train cases (no stage trains on them)\n\n"
            f"`make paper-check`: the default profile's networks and settings, runs in `{folder}`.\n\n"
            + markdown(table) + "\n\n" + "\n".join(unsolved_lines(folder)) + "\n")
    Path(out).mkdir(parents=True, exist_ok=True)
    write_text(Path(out) / "REPORT.md", text)
    print(text)


if __name__ == "__main__":
    main(*sys.argv[1:3])
