"""One trial: an *execution* world (standing in for reality) and a separate *planning* world.

Loop (paper §V, docs/REFERENCE.md §8 "Main loop"): observe; if the best grasp scores above
``grasp_threshold``, grasp (a success ends the trial); otherwise plan one push in the planning
world and execute it. The trial fails when the target leaves the workspace, the simulator blows up,
no push can be planned, or ``max_actions`` is reached (the reference has no cap).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from more.planning.memory import EpisodeMemory
from more.planning.model import PlanningModel
from more.planning.planners import Planner
from more.search.types import Node, SearchResult
from more.viz import NullRecorder, Recorder
from more.world.cases import Case
from more.world.config import SimConfig
from more.world.grasp import GraspEvaluator
from more.world.world import World

DISAGREEMENTS = ("push", "grasp")


@dataclass(frozen=True)
class EpisodeConfig:
    """Attributes: max_actions: the action cap (pushes and grasps); grasp_threshold: execute a grasp
    above this score (0.8, docs/DESIGN.md §6); disagreement: when the execution evaluator will not
    grasp but the planning evaluator calls the state graspable (above its terminal threshold):
    ``push`` searches for a push anyway (the root of a search is never terminal), ``grasp`` executes
    the planning evaluator's grasp."""

    max_actions: int = 15
    grasp_threshold: float = 0.8
    disagreement: str = "push"

    def __post_init__(self) -> None:
        if self.disagreement not in DISAGREEMENTS:
            raise ValueError(f"episode.disagreement must be one of {DISAGREEMENTS}, got {self.disagreement!r}")


@dataclass(frozen=True)
class TrialSetup:
    """What a trial is played with: one value for the evaluation, the robot stage, data collection
    and the lifelong rounds (picklable: a planner holding a torch PPN prior pickles with its weights,
    so a worker gets the very network the caller loaded).

    Attributes:
        planner: chooses each push (``more.planning.planners``).
        sim: the settings of both worlds, execution and planning.
        grasp: decides execution grasps (executed above ``episode.grasp_threshold``).
        planning_grasp: scores the planning world's states (terminal above 1.0); None: ``grasp``.
        episode: the action cap, grasp threshold and disagreement rule.
    """

    planner: Planner
    sim: SimConfig
    grasp: GraspEvaluator
    planning_grasp: GraspEvaluator | None = None
    episode: EpisodeConfig = EpisodeConfig()

    @property
    def label(self) -> str:
        """``<planner>-<budget>``, as progress bars and logs name a run."""
        return f"{self.planner.name}-{self.planner.budget}"


@dataclass(frozen=True)
class Trial:
    """One (case, trial) work item: its seed (``more.infra.seeding.trial_seed``, which fixes every
    random choice of the trial), and whether it is recorded."""

    case: Case
    trial: int
    seed: int
    record: bool = False

    @property
    def name(self) -> str:
        return f"{self.case.name}-t{self.trial}"


@dataclass(frozen=True)
class Episode:
    """One trial's row of ``episodes.csv`` (docs/DESIGN.md §4), plus why it ended.

    Attributes:
        completed: 1 when the target was retrieved. num_actions: pushes + grasp attempts.
        plan_s / exec_s / total_s: wall seconds planning, executing and observing in the execution
            world, and in all (after the scene load).
        reason: ``grasped``, ``target_lost``, ``blowup``, ``no_push``, ``action_cap`` or ``target_unseen``
            (the robot stage's perception found no target at the start: no action is taken).
        decisions: searches run; simulations: transitions they simulated.
        actions: the executed actions, ``p r0 c0 r1 c1`` (push, pixels) or ``g r c i`` (grasp at pixel
            (r, c), orientation i), separated by ``;``.
        faults: the push rule's verdict on each executed push (``more.world.push_rule``; ``-`` for a
            valid one), separated by ``;``: a ``block_off_table`` here is a push planning would
            have rejected.
    """

    case: str
    trial: int
    seed: int
    planner: str
    budget: int
    completed: int
    num_actions: int
    num_pushes: int
    grasp_attempts: int
    grasp_successes: int
    plan_s: float
    exec_s: float
    total_s: float
    reason: str
    decisions: int
    simulations: int
    actions: str = ""
    faults: str = ""

    def row(self) -> dict:
        return asdict(self)


def run_episode(setup: TrialSetup, trial: Trial, execution: World, planning: World,
                recorder: Recorder | NullRecorder | None = None,
                on_search: Callable[[int, SearchResult], None] | None = None) -> Episode:
    """Play ``trial`` with ``setup`` in the two worlds; the trial's seed fixes every random choice
    (candidate order, rollouts). When the execution and planning evaluators disagree,
    ``setup.episode.disagreement`` says what happens; ``on_search(step, result)`` sees every search
    (data collection dumps its tree). A failed grasp is an action and the trial goes on, unless it
    lost the target. ``execution`` may be any world that observes and acts (the robot stage's
    perceived scene)."""
    case, planner, grasp, config = trial.case, setup.planner, setup.grasp, setup.episode
    rec = recorder or NullRecorder()
    rng = np.random.default_rng(trial.seed)
    execution.load(case)
    planning.load(case)
    memory = EpisodeMemory()
    model = PlanningModel(planning, setup.planning_grasp or grasp, rng, observer=_search_timeline(rec), memory=memory)
    t0 = time.perf_counter()
    plan_s = 0.0
    pushes = attempts = successes = decisions = simulations = 0
    trace: list[str] = []
    faults: list[str] = []  # the push rule's verdict on each executed push (more.world.push_rule)
    reason = "action_cap"
    step = 0
    # a simulated world always starts with its target on the table; a perceived one may not see it
    actions = 0 if execution.target_index in execution.outside() else config.max_actions
    if not actions:
        reason = "target_unseen"
    for step in range(actions):
        obs = execution.observe()
        best = grasp.evaluate(obs)
        rec.log_observation(obs, step)
        _log_world(rec, execution, step)
        rec.log_scalars(step, q=best.score)
        if best.score <= config.grasp_threshold and config.disagreement == "grasp" and model.grasp is not grasp:
            planned = model.grasp.evaluate(obs)
            best = planned if planned.score > model.terminal_threshold else best
        if best.score > config.grasp_threshold:
            attempts += 1
            trace.append(f"g {best.row} {best.col} {best.angle_index}")
            out = execution.grasp(best.world_xy(execution.workspace), best.angle, best.surface_z(obs))
            rec.log_grasp((best.row + 0.5, best.col + 0.5), best.angle, step, success=out.success)
            if rec.enabled:
                sim = planning.config  # the grasp's geometry (World.grasp)
                rec.log_grasp_path(best.world_xy(execution.workspace), best.angle,
                                   max(best.surface_z(obs) - sim.grasp_depth, 0.002), sim.lift_height, step,
                                   success=out.success)
            if out.success:
                successes += 1
                reason = "grasped"
                break
            if not out.valid:
                reason = "blowup"
                break
            if execution.target_index in execution.outside():  # lifted and dropped off the table
                reason = "target_lost"
                break
            continue
        t_plan = time.perf_counter()
        here = execution.snapshot()
        memory.visit(here.positions())
        result = planner.plan(model, here, rng, obs)
        plan_s += time.perf_counter() - t_plan
        if on_search is not None:
            on_search(step, result)
        decisions += 1
        simulations += result.stats.simulations
        rec.log_scalars(step, plan_s=plan_s, simulations=result.stats.simulations, value=result.value)
        _log_tree(rec, result, model.simulated, step, obs, with_prior=getattr(planner, "prior", None) is not None)
        if result.action is None:
            reason = "no_push"
            break
        push = result.action
        trace.append(f"p {push.start[0]} {push.start[1]} {push.end[0]} {push.end[1]}")
        rec.log_push(push.start, push.end, step)
        rec.log_push_path(*push.to_world(execution.workspace), planning.config.push_z, step)
        memory.executing(here.positions(), push)
        out = execution.push(*push.to_world(execution.workspace))
        pushes += 1
        faults.append(out.fault)
        if out.fault == "blowup":
            reason = "blowup"
            break
        if out.fault == "target_off_table" or execution.target_index in execution.outside():
            reason = "target_lost"
            break
    else:
        step = actions
    if reason != "target_unseen":  # an unseen start has no state to show
        rec.log_observation(execution.observe(), step + 1)
        _log_world(rec, execution, step + 1)
    total = time.perf_counter() - t0
    return Episode(case.name, trial.trial, trial.seed, planner.name, planner.budget, int(reason == "grasped"),
                   pushes + attempts,
                   pushes, attempts, successes, plan_s, total - plan_s, total, reason, decisions, simulations,
                   ";".join(trace), ";".join(f or "-" for f in faults))


def _log_world(rec: Recorder | NullRecorder, execution: World, step: int) -> None:
    """The execution side's blocks in 3-D and, on the robot stage, the true blocks beside them
    (``PerceivedScene.true_blocks``) and the camera frame the blocks were perceived from (``last_frame``)."""
    if not rec.enabled:
        return
    rec.log_blocks(execution.placed_blocks(), step, workspace=execution.workspace)
    truth = getattr(execution, "true_blocks", None)  # the simulated reality's: beside the belief
    if truth is not None:
        rec.log_true_blocks(truth(), step, workspace=execution.workspace)
    frame = getattr(execution, "last_frame", None)
    if frame is not None:
        rec.log_camera(frame, step)


def _search_timeline(rec: Recorder | NullRecorder):
    """Every state the planning world simulates, on the recording's ``search`` timeline."""
    if not rec.enabled:
        return None
    return lambda obs, simulated: rec.log_observation(obs, simulated, timeline="search", path="search/sim")


def _log_tree(rec: Recorder | NullRecorder, result: SearchResult, search_step: int, episode_step: int, obs,
              with_prior: bool = False) -> None:
    if not rec.enabled:
        return
    chosen = {id(result.root)}
    node: Node = result.root
    for action in result.path:
        node = node.children[action]
        chosen.add(id(node))
    nodes = [dict(id=n.uid, parent=n.parent.uid if n.parent else None, depth=n.depth, visits=n.visits,
                  value=n.best_return, reward=n.step.reward,
                  action=None if n.action is None else (n.action.start, n.action.end), chosen=id(n) in chosen,
                  prior=n.prior if with_prior and n.parent is not None else None)
             for n in result.root.iter_nodes()]
    rec.log_tree_nodes(search_step, nodes, state=obs, extra_times={"episode": episode_step})
