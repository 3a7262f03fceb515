"""Table IV on every novel hard case (``make novel-check``): MORE-10, MCTS-10 and the PPN through
``robot=sim_real`` on all 22 cases of ``cases=novel_hard`` under each perception (the default
profile's ``novel_eval`` stages play MORE-10 on its first 3), with the pipeline's networks and
settings; and the suite's hardness: MCTS-50 on it in simulation (true shapes, no perception) beside
the pipeline's MCTS-50 on the generated hard suite. Writes ``reports/novel_check/REPORT.md`` from the
runs (``<runs>/<perception>/<planner>-<budget>/``, ``<runs>/hardness/mcts-50/``):

    python -m reports.novel_check runs/manual/novel reports/novel_check runs/evaluate/hard/mcts-50
"""

from __future__ import annotations

import sys
from pathlib import Path

import pandas as pd

from more.evaluation.results import RunDir
from more.infra.atomic import write_text
from reports.build import _checks
from reports.novel import novel_checks, novel_markdown, novel_runs, novel_table
from reports.tables import _num, results_table, to_markdown


def unsolved_lines(root: Path) -> list[str]:
    """One line per run: its unsolved cases and how each ended."""
    lines = []
    for perception, runs in novel_runs(root).items():
        for run in runs:
            bad = run.episodes().query("completed == 0")
            ends = ", ".join(f"{r.case} ({r.reason})" for r in bad.itertuples()) or "none"
            lines.append(f"- {run.label} on {perception}: unsolved {ends}")
    return lines


def hardness_lines(novel: Path, hard: Path) -> list[str]:
    """MCTS-50 on the novel suite (``novel``) beside MCTS-50 on the hard suite (``hard``): every case
    counted (an unsolved trial charged the action cap), and the verdict "at least as hard": MCTS-50
    completes no more of the novel suite and needs no fewer counted actions per case on it."""
    head = "## The novel suite's hardness for MCTS-50 (simulation, true shapes)\n"
    missing = [str(p) for p in (novel, hard) if not (p / "episodes.csv").is_file()]
    if missing:
        return [head, f"No run in {', '.join(missing)}.\n"]
    table = results_table([RunDir(novel, "mcts", 50), RunDir(hard, "mcts", 50)], {})
    rows = [{"suite": suite, "method": r.method, "counted actions": _num(r.counted, "{:.2f}"),
             "actions (solved cases)": _num(r.actions, "{:.2f}"), "completion": _num(r.completion, "{:.1%}"),
             "unsolved cases": str(int(r.unsolved)), "time per case": _num(r.time_s, "{:.2f} s"),
             "cases x trials": f"{int(r.cases)} x {int(r.trials)}"}
            for suite, r in zip(("novel hard", "generated hard"), table.itertuples(), strict=True)]
    (ca, cb), (a, b) = table["completion"], table["counted"]
    verdict = "yes" if ca <= cb and a >= b else "**no**"
    return [head, f"`{novel}` against `{hard}` (the pipeline's `evaluate_mcts@hard-50`).\n",
            to_markdown(pd.DataFrame(rows)), "",
            f"At least as hard for MCTS-50: {verdict} (completion {ca:.1%} against {cb:.1%}, counted actions "
            f"{a:.2f} against {b:.2f}; both needed: no higher completion, no fewer counted actions).\n"]


def main(runs: str, out: str, hard: str | None = None) -> None:
    root = Path(runs)
    table = novel_table(root)
    if table is None:
        raise SystemExit(f"no novel-object runs under {root} (<perception>/<planner>-<budget>/episodes.csv)")
    checks = pd.DataFrame(_checks(novel_checks(root)), columns=["target (issue 31)", "met", "ours"])
    text = ("# Table IV on every novel hard case\n\n"
            f"`make novel-check`: each planner through `robot=sim_real` on the novel suite, the default profile's "
            f"networks and settings, runs in `{root}`.\n\n" + novel_markdown(table) + "\n" + to_markdown(checks)
            + "\n\n" + "\n".join(unsolved_lines(root)) + "\n")
    if hard is not None:
        text += "\n" + "\n".join(hardness_lines(root / "hardness" / "mcts-50", Path(hard)))
    Path(out).mkdir(parents=True, exist_ok=True)
    write_text(Path(out) / "REPORT.md", text)
    print(text)


if __name__ == "__main__":
    main(*sys.argv[1:4])
