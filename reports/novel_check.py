"""Table IV on every novel hard case (``make novel-check``): MORE-10 through ``robot=sim_real`` on
all 22 cases of ``cases=novel_hard`` under each perception (the default profile's ``novel_eval``
stages play its first 3), with the pipeline's networks and settings. Writes
``reports/novel_check/REPORT.md`` from the runs (``<runs>/<perception>/more-10/``):

    python -m reports.novel_check runs/manual/novel reports/novel_check
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from more.infra.atomic import write_text
from reports.novel import novel_checks, novel_markdown, novel_runs, novel_table
from reports.tables import to_markdown


def unsolved_lines(root: Path) -> list[str]:
    """One line per run: its unsolved cases and how each ended."""
    lines = []
    for perception, runs in novel_runs(root).items():
        for run in runs:
            bad = run.episodes().query("completed == 0")
            ends = ", ".join(f"{r.case} ({r.reason})" for r in bad.itertuples()) or "none"
            lines.append(f"- {run.label} on {perception}: unsolved {ends}")
    return lines


def main(runs: str, out: str) -> None:
    root = Path(runs)
    table = novel_table(root)
    if table is None:
        raise SystemExit(f"no novel-object runs under {root} (<perception>/<planner>-<budget>/episodes.csv)")
    checks = pd.DataFrame([(c, "-" if m is None else "yes" if m else "**no**", n) for c, m, n in novel_checks(root)],
                          columns=["target (issue 31)", "met", "ours"])
    text = ("# Table IV on every novel hard case\n\n"
            f"`make novel-check`: MORE-10 through `robot=sim_real` on the novel suite, the default profile's "
            f"networks and settings, runs in `{root}`.\n\n" + novel_markdown(table) + "\n" + to_markdown(checks)
            + "\n\n" + "\n".join(unsolved_lines(root)) + "\n")
    Path(out).mkdir(parents=True, exist_ok=True)
    write_text(Path(out) / "REPORT.md", text)
    print(text)


if __name__ == "__main__":
    main(*sys.argv[1:3])
