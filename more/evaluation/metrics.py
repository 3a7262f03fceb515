"""Evaluation metrics exactly as the reference computes them (docs/DESIGN.md §5, docs/REFERENCE.md §12).

Per case: actions = all actions of all trials (pushes and every grasp, failed ones included) /
successful trials; completion = successful trials / trials; grasp success = successful grasps /
grasp attempts; time = mean total seconds per trial. Each reported figure is the unweighted mean
over cases. A case with no successful trial has no defined actions figure (division by zero in the
reference): it is left out of that mean, and ``cases_unsolved`` says how many were.
"""

from __future__ import annotations

import pandas as pd

EPISODE_COLUMNS = ["case", "trial", "seed", "planner", "budget", "completed", "num_actions", "num_pushes",
                   "grasp_attempts", "grasp_successes", "plan_s", "exec_s", "total_s"]
"""The ``episodes.csv`` contract (docs/DESIGN.md §4); extra columns follow these."""
SUMMARY_COLUMNS = ["planner", "budget", "cases", "trials", "actions_per_case", "time_s", "completion",
                   "grasp_success"]
"""The ``summary.csv`` contract (docs/DESIGN.md §4)."""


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
