"""A scripted demo episode: the stand-in main job until the planners exist.

Policy: grasp when the analytic score is above ``grasp_threshold``; otherwise try up to
``candidates`` sampled pushes in a separate *planning* world (snapshot, push, score, restore) and
execute the one that leaves the best grasp score in the *execution* world. Every step is recorded.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from more.actions import sample_pushes
from more.cases import Case
from more.grasp.base import GraspEvaluator
from more.record import NullRecorder, Recorder
from more.sim.config import SimConfig
from more.sim.world import World


@dataclass(frozen=True)
class DemoResult:
    """What one demo episode did. ``actions`` counts pushes and grasps; times are wall seconds."""

    case: str
    success: bool
    actions: int
    pushes: int
    grasps: int
    reason: str
    seconds: float


def run_demo(case: Case, grasp: GraspEvaluator, sim: SimConfig, recorder: Recorder | NullRecorder,
             seed: int = 0, max_actions: int = 6, candidates: int = 8, grasp_threshold: float = 0.8) -> DemoResult:
    rng = np.random.default_rng(seed)
    t0 = time.perf_counter()
    execution, planning = World(sim), World(sim)
    try:
        execution.load(case)
        planning.load(case)
        pushes = grasps = 0
        reason = "action_cap"
        success = False
        for step in range(max_actions):
            obs = execution.observe()
            best = grasp.evaluate(obs)
            recorder.log_observation(obs, step)
            recorder.log_scalars(step, q=best.score)
            if best.score > grasp_threshold:
                out = execution.grasp(best.world_xy(execution.workspace), best.angle, best.surface_z(obs))
                grasps += 1
                recorder.log_grasp((best.row + 0.5, best.col + 0.5), best.angle, step, success=out.success)
                if out.success:
                    success, reason = True, "grasped"
                    break
                continue
            snap = execution.snapshot()
            options = sample_pushes(obs, rng)[:candidates]
            if not options:
                reason = "no_push"
                break
            scores = []
            for push in options:
                planning.restore(snap)
                out = planning.push(*push.to_world(planning.workspace))
                ok = out.valid and not out.outside
                scores.append(grasp.evaluate(planning.observe()).score if ok else -1.0)
            push = options[int(np.argmax(scores))]
            recorder.log_push(push.start, push.end, step)
            recorder.log_scalars(step, predicted_q=max(scores))
            out = execution.push(*push.to_world(execution.workspace))
            pushes += 1
            if not out.valid:
                reason = f"invalid_push:{out.reason}"
                break
            if execution.target_index in out.outside:
                reason = "target_lost"
                break
        else:
            step = max_actions
        recorder.log_observation(execution.observe(), step + 1)
        return DemoResult(case.name, success, pushes + grasps, pushes, grasps, reason, time.perf_counter() - t0)
    finally:
        execution.close()
        planning.close()
