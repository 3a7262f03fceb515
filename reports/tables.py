"""The paper's tables rebuilt from evaluation runs (``more.evaluation.results``), each with the paper's rows
next to ours, and the issue's "must reach" checks. Every number is recomputed from episodes.csv."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import pandas as pd

from more.evaluation.metrics import counted_actions, identical_trials, per_case, unsolved_cases
from more.evaluation.results import Paired, RunDir, find_runs, paired_difference, pick
from more.robot.scene import perception_summary
from reports import paper


def table_runs(suite_dir: Path, budget: int | None) -> list[RunDir]:
    """The rows of Table I / II: MORE-b, MCTS-b (b = ``budget``, or the largest run) and the PPN."""
    runs = find_runs(suite_dir)
    out = [pick(runs, p, budget) or pick(runs, p) for p in ("more", "mcts")] + [pick(runs, "ppn")]
    return [r for r in out if r is not None]


def results_table(runs: Sequence[RunDir], quoted: Mapping[str, tuple], time: str = "time_s",
                  cap: int | None = None) -> pd.DataFrame:
    """``source, method, actions, counted, cap, time_s, completion, grasp_success, cases, trials, unsolved,
    identical``: ours first, then the paper's quoted rows. ``actions`` is the reference's figure (a case
    with no success left out); ``counted`` counts every case (``counted_actions``, an unsolved trial
    charged ``cap``; None: the run's own ``action_cap``); ``unsolved``: cases with an unsolved trial;
    ``identical``: N when each case's N trials are identical (``identical_trials``), else 0. ``time``:
    the summary column shown as time (``plan_s`` for Table III, which reports planning only)."""
    rows = []
    for run in runs:
        s, episodes = run.summary(), run.episodes()
        charge = run.action_cap() if cap is None else cap
        rows.append(dict(source="ours", method=run.label, actions=s["actions_per_case"],
                         counted=float(counted_actions(episodes, charge).mean()), cap=charge, time_s=s[time],
                         completion=s["completion"], grasp_success=s["grasp_success"], cases=int(s["cases"]),
                         trials=int(s["trials"]), unsolved=len(unsolved_cases(episodes)),
                         identical=identical_trials(episodes)))
    for method, values in quoted.items():
        rows.append(dict(source="paper", method=method, **dict(zip(paper.COLUMNS, values, strict=True))))
    return pd.DataFrame(rows)


def to_markdown(cells: pd.DataFrame) -> str:
    """A frame of formatted cells as a GitHub (pipe) table, by pandas' ``to_markdown`` (tabulate): the
    cells as given (no number parsing) and unpadded, so that a row reads ``| a | b |``."""
    return cells.to_markdown(index=False, tablefmt="pipe", stralign=None, numalign=None, disable_numparse=True)


def markdown(table: pd.DataFrame) -> str:
    """A GitHub table: actions 2 decimals (the reference's, then every case counted), completion and
    the number of cases with an unsolved trial beside them, time in s, percentages; ``N identical
    trials`` where every case's trials are identical (one sample per case, not N); missing values as '-'."""
    ours = table[table["source"] == "ours"]
    caps = sorted({int(c) for c in ours["cap"]}) if "cap" in ours else []
    counted = "counted actions" + (f" (unsolved trial +{'/'.join(map(str, caps))})" if caps else "")
    rows = []
    for r in table.itertuples():
        mine = r.source == "ours"
        size = (f"{int(r.cases)} x {int(r.trials)}" + (" identical trials" if r.identical else "")) if mine else "-"
        rows.append({"": r.source, "method": r.method, "actions": _num(r.actions, "{:.2f}"),
                     counted: _num(r.counted, "{:.2f}") if mine else "-",
                     "completion": _num(r.completion, "{:.1%}"),
                     "unsolved cases": str(int(r.unsolved)) if mine else "-",
                     "time": _num(r.time_s, "{:.2f} s"), "grasp success": _num(r.grasp_success, "{:.1%}"),
                     "cases x trials": size})
    columns = ["", "method", "actions", counted, "completion", "unsolved cases", "time", "grasp success",
               "cases x trials"]
    return to_markdown(pd.DataFrame(rows, columns=columns)) + "\n"


def frame_markdown(frame: pd.DataFrame) -> str:
    """Any table as GitHub markdown, floats to 3 significant digits."""
    def cell(v) -> str:
        return _num(v, "{:.3g}") if isinstance(v, float) else str(v)
    cells = pd.DataFrame([[cell(v) for v in row] for row in frame.itertuples(index=False)],
                         columns=[str(c) for c in frame.columns])
    return to_markdown(cells)


def _num(v, fmt: str) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else fmt.format(v)


def must_reach(suite_dir: Path, cap: int | None = None) -> list[tuple[str, bool | None, str]]:
    """The claim of the paper on one suite, as issues 6, 17 and 28 state it: (claim, met or None when
    a run is missing, the numbers). Actions are compared case by case over every case (paired, with
    the standard error of the mean difference), an unsolved trial counted as its actions plus the
    action cap (``paired_difference``; ``cap`` None: the runs' own), and a comparison holds only at
    at least the other run's completion; times are ratios of the same runs' mean seconds per case."""
    runs = find_runs(suite_dir)
    mcts50, more10, more50 = pick(runs, "mcts", 50), pick(runs, "more", 10), pick(runs, "more", 50)
    out: list[tuple[str, bool | None, str]] = []

    def paired(run: RunDir, claim: str, se_factor: float) -> tuple[str, bool, str]:
        p = paired_difference(run, mcts50, cap)
        return claim, p.no_more_actions(se_factor), _paired_text(p, run, mcts50)

    def ratio(run: RunDir, most: float) -> tuple[str, bool, str]:
        a, b = run.summary()["time_s"], mcts50.summary()["time_s"]
        return (f"{run.label} time <= {most} x MCTS-50", bool(a / b <= most),
                f"{a:.2f} s vs {b:.2f} s = {a / b:.2f} x")

    def complete(run: RunDir) -> tuple[str, bool, str]:
        episodes = run.episodes()
        per = per_case(episodes)
        return (f"{run.label} completes every case (100 %)", bool((per["completion"] == 1).all()),
                f"{per['completion'].mean():.1%} completion over {len(per)} cases x {int(per['trials'].max())}; "
                f"unsolved: {_cases(unsolved_cases(episodes))}")

    claims = [(more10, "MORE-10 needs no more actions than MCTS-50 (within 2 paired standard errors; every case "
                       "counted, at least MCTS-50's completion)", 2.0, 0.3),
              (more50, "MORE-50 no more actions than MCTS-50 (every case counted, at least MCTS-50's completion)",
               0.0, 0.5)]
    for run, claim, se_factor, most in claims:
        if run and mcts50:
            out += [paired(run, claim, se_factor), ratio(run, most)]
        if run:
            out.append(complete(run))
    ppn = pick(runs, "ppn")
    if ppn:
        s = ppn.summary()
        ref = paper.TABLE_I["PPN"]
        out.append(("PPN alone: <= 4.0 actions per case and >= 95 % completion (paper: "
                    f"{ref[0]:.2f} / {ref[2]:.0%})", bool(s["actions_per_case"] <= 4.0 and s["completion"] >= 0.95),
                    f"{s['actions_per_case']:.2f} actions, {s['completion']:.1%} completion; unsolved: "
                    f"{_cases(unsolved_cases(ppn.episodes()))}"))
        times = {r.label: r.summary()["time_s"] for r in runs}
        fastest = min(times, key=times.__getitem__)
        out.append(("PPN fastest", fastest == "PPN",
                    ", ".join(f"{k} {v:.2f} s" for k, v in sorted(times.items(), key=lambda kv: kv[1]))))
    return out


def _paired_text(p: Paired, a: RunDir, b: RunDir) -> str:
    """Both sides' counted actions, completion and unsolved cases, then the paired difference."""
    def side(run: RunDir, actions: float, completion: float, unsolved: tuple[str, ...]) -> str:
        same = identical_trials(run.episodes())
        return (f"{run.label} {actions:.2f} actions, {completion:.1%} completion, unsolved: {_cases(unsolved)}"
                + (f", {same} identical trials" if same else ""))
    return (f"{side(a, p.actions_a, p.completion_a, p.unsolved_a)} vs "
            f"{side(b, p.actions_b, p.completion_b, p.unsolved_b)}; "
            f"paired difference {p.mean:+.2f} +- {p.se:.2f} (SE) over {p.n} cases, an unsolved trial counted as its "
            f"actions + {p.cap}")


def _cases(names: Sequence[str], most: int = 8) -> str:
    """Case names for a claim's text: ``none``, or the first ``most`` and how many more."""
    if not names:
        return "none"
    shown = ", ".join(names[:most])
    return shown + (f" and {len(names) - most} more" if len(names) > most else "")


def no_push_endings(roots: Sequence[Path]) -> int:
    """Episodes under ``roots`` (every ``episodes.csv`` below them) that ended with no push planned."""
    tables = [pd.read_csv(f) for root in roots if Path(root).is_dir() for f in Path(root).rglob("episodes.csv")]
    return int(sum((t["reason"] == "no_push").sum() for t in tables if "reason" in t))


def real_table(real_dir: Path) -> pd.DataFrame | None:
    """Table III from the robot stage's runs (``runs/real_eval/<planner>-<budget>``), time = planning
    only as in the paper; None when there are none."""
    runs = table_runs(real_dir, 10)
    return results_table(runs, paper.TABLE_III, time="plan_s") if runs else None


def real_checks(real_dir: Path, sim_dir: Path) -> list[tuple[str, bool | None, str]]:
    """Issue 7's targets: MORE-10 through the robot completes every case, its actions per case within
    0.5 of MORE-10 in simulation on the same cases (``sim_dir``: the hard suite's runs), and perception's
    median pose error <= 5 mm / 5 deg (here on the stage's frames)."""
    real, sim = pick(find_runs(real_dir), "more", 10), pick(find_runs(sim_dir), "more", 10)
    out: list[tuple[str, bool | None, str]] = []
    if real is not None:
        per = per_case(real.episodes())
        out.append(("MORE-10 completes all cases", bool((per["completion"] == 1).all()),
                    f"completion {per['completion'].mean():.1%} over {len(per)} cases x {int(per['trials'].max())}"))
        if sim is not None:
            ours = float(per["actions"].mean())
            base = per_case(sim.episodes())
            base = base[base.index.isin(per.index)]["actions"].mean()
            out.append(("MORE-10 actions within 0.5 of simulation on the same cases", bool(abs(ours - base) <= 0.5),
                        f"{ours:.2f} vs {base:.2f} in simulation ({sim.folder})"))
    rows = [pd.read_csv(p) for p in sorted(Path(real_dir).glob("*/perception.csv"))]
    if rows:
        s = perception_summary(pd.concat(rows).to_dict("records"))
        met = s["position_error_mm_median"] <= 5 and s["yaw_error_deg_median"] <= 5
        out.append(("pose error median <= 5 mm / 5 deg", bool(met),
                    f"{s['position_error_mm_median']:.2f} mm / {s['yaw_error_deg_median']:.2f} deg over {s['frames']} "
                    f"frames; shapes {s['shape_accuracy']:.1%} right; {s['missed_per_frame']:.2f} missed and "
                    f"{s['spurious_per_frame']:.2f} spurious blocks per frame"))
    return out


def lifelong_table(rounds: pd.DataFrame) -> pd.DataFrame:
    """The lifelong rounds (``runs/lifelong/rounds.csv``, ``more.evaluation.lifelong``) with each round's change
    against round 0 (or the first row): ``actions_vs_0`` (difference in actions per case) and
    ``time_vs_0`` (ratio of time per case)."""
    t = rounds.sort_values("round").reset_index(drop=True).copy()
    first = t.iloc[0]
    t["actions_vs_0"] = t["actions_per_case"] - first["actions_per_case"]
    t["time_vs_0"] = t["time_s"] / first["time_s"]
    return t


def lifelong_markdown(table: pd.DataFrame) -> str:
    """``lifelong_table`` as a GitHub table."""
    rows = []
    for r in table.itertuples():
        evaluated = "-" if not isinstance(r.eval, str) else f"{r.eval}, {int(r.cases)} x {int(r.trials)}"
        rows.append([str(int(r.round)), str(r.planner_collect), str(int(r.arrangements)), str(int(r.new_transitions)),
                     str(int(r.total_transitions)), _num(r.collect_s, "{:.0f} s"), _num(r.train_s, "{:.0f} s"),
                     evaluated, _num(r.actions_per_case, "{:.2f}"), _num(r.actions_vs_0, "{:+.2f}"),
                     _num(r.time_s, "{:.2f} s"), _num(r.time_vs_0, "{:.2f} x"), _num(r.completion, "{:.1%}"),
                     _num(r.grasp_success, "{:.1%}")])
    columns = ["round", "collected by", "arrangements", "new transitions", "total transitions", "collect", "train",
               "evaluated", "actions", "vs round 0", "time", "vs round 0", "completion", "grasp success"]
    return to_markdown(pd.DataFrame(rows, columns=columns)) + "\n"
