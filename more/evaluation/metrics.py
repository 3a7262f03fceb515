"""Evaluation metrics exactly as the reference computes them (docs/DESIGN.md §5, docs/REFERENCE.md §12).

Per case: actions = all actions of all trials (pushes and every grasp, failed ones included) /
successful trials; completion = successful trials / trials; grasp success = successful grasps /
grasp attempts; time = mean total seconds per trial. Each reported figure is the unweighted mean
over cases. A case with no successful trial has no defined actions figure (division by zero in the
reference): it is left out of that mean, and ``cases_unsolved`` says how many were.

Every case counts (issue 28): the reference figure can reward a planner for failing, since a failed
case drops out of its mean. Comparisons between planners therefore use ``counted_actions``: a solved
trial counts its actions, an unsolved one its actions so far plus the action cap (``ACTION_CAP``, the
episode's ``max_actions``), averaged over each case's trials.
"""

from __future__ import annotations

import pandas as pd

EPISODE_COLUMNS = ["case", "trial", "seed", "planner", "budget", "completed", "num_actions", "num_pushes",
                   "grasp_attempts", "grasp_successes", "plan_s", "exec_s", "total_s"]
"""The ``episodes.csv`` contract (docs/DESIGN.md §4); extra columns follow these."""
SUMMARY_COLUMNS = ["planner", "budget", "cases", "trials", "actions_per_case", "time_s", "completion",
                   "grasp_success"]
"""The ``summary.csv`` contract (docs/DESIGN.md §4)."""
ACTION_CAP = 15
"""The default ``EpisodeConfig.max_actions`` (``conf/episode/default.yaml``): what an unsolved trial is
charged on top of its actions when a run's own cap is unknown."""


def per_case(episodes: pd.DataFrame) -> pd.DataFrame:
    """One row per case: actions, completion, grasp_success, time_s, plan_s (see the module doc)."""
    g = episodes.groupby("case", sort=True)
    out = pd.DataFrame({
        "trials": g["trial"].count(),
        "successes": g["completed"].sum(),
        "actions_total": g["num_actions"].sum(),
        "grasp_attempts": g["grasp_attempts"].sum(),
        "grasp_successes": g["grasp_successes"].sum(),
        "time_s": g["total_s"].mean(),
        "plan_s": g["plan_s"].mean(),
    })
    out["actions"] = out["actions_total"] / out["successes"].where(out["successes"] > 0)  # NaN: unsolved
    out["completion"] = out["successes"] / out["trials"]
    out["grasp_success"] = out["grasp_successes"] / out["grasp_attempts"].where(out["grasp_attempts"] > 0)
    return out


def summarise(episodes: pd.DataFrame) -> pd.DataFrame:
    """The one-row ``summary.csv`` of one planner and budget."""
    cases = per_case(episodes)
    row = {
        "planner": str(episodes["planner"].iloc[0]),
        "budget": int(episodes["budget"].iloc[0]),
        "cases": len(cases),
        "trials": int(cases["trials"].max()),
        "actions_per_case": float(cases["actions"].mean()),  # NaN (unsolved) cases skipped
        "time_s": float(cases["time_s"].mean()),
        "completion": float(cases["completion"].mean()),
        "grasp_success": float(cases["grasp_success"].mean()),
        "plan_s": float(cases["plan_s"].mean()),
        "cases_unsolved": int((cases["successes"] == 0).sum()),
    }
    return pd.DataFrame([row], columns=[*SUMMARY_COLUMNS, "plan_s", "cases_unsolved"])


def counted_actions(episodes: pd.DataFrame, cap: int = ACTION_CAP) -> pd.Series:
    """Actions per case with every trial counted, indexed by case (sorted).

    The rule: a solved trial (``completed == 1``) counts its ``num_actions``; an unsolved trial
    (``completed == 0``) counts its ``num_actions`` so far plus ``cap`` (the episode's action cap,
    ``max_actions``), so that failing is never cheaper than the longest success could be. A case's
    figure is the mean over its trials. E.g. with cap 15, a trial that fails after 3 actions counts 18.
    """
    charged = episodes["num_actions"] + (episodes["completed"] == 0) * cap
    return charged.groupby(episodes["case"], sort=True).mean().rename("counted_actions")


def unsolved_cases(episodes: pd.DataFrame) -> list[str]:
    """The cases (sorted) with at least one unsolved trial: those ``counted_actions`` charged the cap."""
    failed = episodes.loc[episodes["completed"] == 0, "case"]
    return sorted(str(c) for c in failed.unique())


def identical_trials(episodes: pd.DataFrame) -> int:
    """The number of trials per case when a case was played more than once and every case's trials are
    identical (same executed ``actions`` and same ``completed``), as a deterministic planner's are;
    else 0. Identical trials are one sample per case, not ``trials`` independent ones. Without the
    ``actions`` column (the executed actions) nothing can be told apart, so 0."""
    if "actions" not in episodes or episodes.empty:
        return 0
    counts = episodes.groupby("case")["trial"].count()
    if counts.nunique() != 1 or int(counts.iloc[0]) < 2:
        return 0
    trace = episodes["actions"].fillna("")  # an episode with no action reads back as NaN
    same = pd.DataFrame({"case": episodes["case"], "trace": trace, "done": episodes["completed"]})
    distinct = same.drop_duplicates().groupby("case").size()
    return int(counts.iloc[0]) if bool((distinct == 1).all()) else 0
