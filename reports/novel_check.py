"""Table IV on every novel hard case (``make novel-check``): MORE-10, MCTS-10 and the PPN through
``robot=sim_real`` on all 22 cases of ``cases=novel_hard`` under each perception (the default
profile's ``novel_eval`` stages play MORE-10 on its first 3), with the pipeline's networks and
settings; and the suite's hardness: MCTS-50 on it in simulation (true shapes, no perception), 5 trials
per case, beside the claim's MCTS-50 on the generated hard suite (22 x 5, ``make claim``). Writes
``reports/novel_check/REPORT.md`` from the runs (``<runs>/<perception>/<planner>-<budget>/``,
``<runs>/hardness/mcts-50/``):

    python -m reports.novel_check runs/manual/novel reports/novel_check runs/claim-profile/runs/evaluate/hard/mcts-50
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pandas as pd

from more.evaluation.metrics import counted_actions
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


SE_FACTOR = 2.0
"""Standard errors of the difference the novel suite's counted actions may fall below the hard suite's."""


def _counted_se(run: RunDir) -> float:
    """Standard error of the mean counted actions over the run's cases (each case its trials' mean)."""
    per_case = counted_actions(run.episodes(), run.action_cap())
    return float(per_case.std(ddof=1) / math.sqrt(len(per_case))) if len(per_case) > 1 else math.nan


def hardness_lines(novel: Path, hard: Path) -> list[str]:
    """MCTS-50 on the novel suite (``novel``) beside MCTS-50 on the hard suite (``hard``), every case
    counted (an unsolved trial charged the action cap). "At least as hard": MCTS-50 completes no more
    of the novel suite, and its counted actions per case there are not lower by more than
    ``SE_FACTOR`` standard errors of the difference, the noise allowance of the claim's "no more
    actions than" (the suites hold other cases, so the error is unpaired:
    sqrt(se_novel^2 + se_hard^2), each over cases). The verdict by the means alone is given too."""
    head = "## The novel suite's hardness for MCTS-50 (simulation, true shapes)\n"
    missing = [str(p) for p in (novel, hard) if not (p / "episodes.csv").is_file()]
    if missing:
        return [head, f"No run in {', '.join(missing)}.\n"]
    runs = [RunDir(novel, "mcts", 50), RunDir(hard, "mcts", 50)]
    table = results_table(runs, {})
    errors = [_counted_se(run) for run in runs]
    rows = [{"suite": suite, "method": r.method, "counted actions": _num(r.counted, "{:.2f}"),
             "+- SE over cases": _num(se, "{:.2f}"),
             "actions (paper's measure)": _num(r.actions, "{:.2f}"), "completion": _num(r.completion, "{:.1%}"),
             "unsolved cases": str(int(r.unsolved)), "time per case": _num(r.time_s, "{:.2f} s"),
             "cases x trials": f"{int(r.cases)} x {int(r.trials)}"}
            for suite, r, se in zip(("novel hard", "generated hard"), table.itertuples(), errors, strict=True)]
    (ca, cb), (a, b) = table["completion"], table["counted"]
    se = math.hypot(*errors)
    no_higher = ca <= cb + 1e-12  # means of per-case fractions, summed in other orders: allow rounding
    within = no_higher and (a - b >= -SE_FACTOR * se if not math.isnan(se) else a >= b)
    means = no_higher and a >= b
    return [head, f"`{novel}` against `{hard}`.\n",
            to_markdown(pd.DataFrame(rows)), "",
            f"At least as hard for MCTS-50: {'yes' if within else '**no**'} (completion {ca:.1%} against {cb:.1%}, "
            f"no higher needed; counted actions {a:.2f} against {b:.2f}, {a - b:+.2f} +- {se:.2f} (SE), not lower by "
            f"more than {SE_FACTOR:g} SE needed). By the means alone: {'yes' if means else '**no**'} (no higher "
            f"completion, no fewer counted actions).\n"]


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
