"""The robot stage's evaluation: every case x trial through a ``Robot``, planning on perception.

Same trials, seeds, resume log and CSVs as ``more.evaluation.trials`` (``plan_s`` is planning only; the
execution time holds the robot's motions, the captures and perception), plus ``perception.csv``
(``more.robot.scene.PERCEPTION_COLUMNS``) when the robot can be scored (the simulated reality).
A trial's perception rows are appended to ``perception.jsonl`` before its episode row, so a trial
killed in between runs again and its last rows win.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from more.evaluation.episode import Episode, Trial, TrialSetup, run_episode
from more.evaluation.trials import RunLog, TrialPlan, run_trials
from more.infra.atomic import write_csv, write_json
from more.infra.resume import open_log, read_rows
from more.robot.base import Robot
from more.robot.perception import PerceptionConfig
from more.robot.scene import PERCEPTION_COLUMNS, BeliefWorld, PerceivedScene, perception_summary
from more.viz import NullRecorder, Recorder
from more.world.cases import Case


def evaluate_robot(cases: Sequence[Case], setup: TrialSetup, robot: Robot, plan: TrialPlan, log: RunLog,
                   perception: PerceptionConfig | None = None) -> pd.DataFrame:
    """Run ``setup``'s planner through ``robot`` (module docstring); returns the episodes table. Both
    resume logs carry ``log.stamp`` (``more.evaluation.trials.RunLog``)."""
    truth = getattr(robot, "hidden_truth", None)  # only the simulated reality can be scored
    out = log.out
    rows_log = out / "perception.jsonl"
    with BeliefWorld(setup.sim) as belief, open_log(rows_log, log.stamp, log.resume) as sink:
        scene = PerceivedScene(robot, belief, perception or PerceptionConfig(), truth)

        def play(item: Trial, recorder: Recorder | NullRecorder) -> Episode:
            scene.seed = item.seed
            ep = run_episode(setup, item, scene, belief, recorder)
            if truth is not None:
                sink.append(dict(case=item.case.name, trial=item.trial, seed=item.seed, rows=scene.rows))
            return ep

        table = run_trials(cases, setup.label, plan, log, play)
    if truth is not None:
        wanted = {(t.case.name, t.trial, t.seed) for t in plan.items(cases)}
        rows = _perception_rows(rows_log, wanted)
        write_csv(out / "perception.csv", pd.DataFrame(rows, columns=PERCEPTION_COLUMNS))
        write_json(out / "perception.json", perception_summary(rows))
    return table


def _perception_rows(log: Path, wanted: set[tuple[str, int, int]]) -> list[dict]:
    last: dict[tuple[str, int, int], list[dict]] = {}
    for entry in read_rows(log):
        key = (entry["case"], int(entry["trial"]), int(entry["seed"]))
        last[key] = [dict(case=key[0], trial=key[1], seed=key[2], **r) for r in entry["rows"]]
    return [r for key in sorted(last) if key in wanted for r in last[key]]


__all__ = ["evaluate_robot"]
