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
from typing import Any

import pandas as pd

from more.evaluation.episode import Episode, EpisodeConfig, run_episode
from more.evaluation.trials import run_trials
from more.infra.atomic import write_csv, write_json
from more.infra.resume import open_log, read_rows
from more.infra.seeding import trial_seed
from more.planning.planners import Planner
from more.robot.base import Robot
from more.robot.perception import PerceptionConfig
from more.robot.scene import PERCEPTION_COLUMNS, BeliefWorld, PerceivedScene, perception_summary
from more.viz import NullRecorder, Recorder
from more.world.cases import Case
from more.world.config import SimConfig
from more.world.grasp import GraspEvaluator


def evaluate_robot(cases: Sequence[Case], planner: Planner, robot: Robot, sim: SimConfig, grasp: GraspEvaluator,
                   trials: int, seed: int, out: Path, record: str = "first", episode: EpisodeConfig | None = None,
                   planning_grasp: GraspEvaluator | None = None,
                   perception: PerceptionConfig | None = None, stamp: Any = None, resume: bool = True) -> pd.DataFrame:
    """Run the planner through ``robot`` (module docstring); returns the episodes table. Both resume
    logs carry ``stamp`` (``more.evaluation.trials.run_trials``)."""
    truth = getattr(robot, "hidden_truth", None)  # only the simulated reality can be scored
    log = out / "perception.jsonl"
    with BeliefWorld(sim) as belief, open_log(log, stamp, resume) as sink:
        scene = PerceivedScene(robot, belief, perception or PerceptionConfig(), truth)

        def play(case: Case, trial: int, s: int, recorder: Recorder | NullRecorder) -> Episode:
            scene.seed = s
            ep = run_episode(case, trial, s, planner, scene, belief, grasp, episode, recorder, planning_grasp)
            if truth is not None:
                key = dict(case=case.name, trial=trial, seed=s)
                sink.append(dict(**key, rows=scene.rows))
            return ep

        table = run_trials(cases, planner, trials, seed, out, play, record, stamp, resume)
    if truth is not None:
        wanted = {(c.name, t, trial_seed(seed, c.name, t)) for c in cases for t in range(trials)}
        rows = _perception_rows(log, wanted)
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
