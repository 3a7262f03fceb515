"""What the entry points that play trials (evaluate, real_eval, demo, collect_push, lifelong) build
from their composed config: the trial setup, the trials and resume log, the fan-out. Apart from
``compose`` so that the training entry points import none of the evaluation code."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from hydra.utils import instantiate
from omegaconf import OmegaConf

from more.evaluation.episode import TrialSetup
from more.evaluation.trials import RunLog, TrialPlan, record_mode
from more.infra.fanout import Fanout
from more.world.cases import Case
from pipelines.compose import case_suite, grasp_evaluators, run_stamp


def trial_setup(cfg: Any, planner: Any | None = None, grasp: Any | None = None) -> TrialSetup:
    """What a trial is played with, from an entry point's ``planner``, ``sim``, ``grasp`` and
    ``episode`` nodes (``planner`` or ``grasp``: another node in their place, as the lifelong
    collection's)."""
    execution, planning = grasp_evaluators(cfg.grasp if grasp is None else grasp)
    return TrialSetup(instantiate(cfg.planner if planner is None else planner), instantiate(cfg.sim), execution,
                      planning, instantiate(cfg.episode))


def trial_run(cfg: Any, extra: tuple[str, ...] = ()) -> tuple[list[Case], TrialSetup, TrialPlan, RunLog]:
    """An evaluation entry point's cases, setup, trials and resume log, from its ``cases``, ``limit``,
    ``trials``, ``seed``, ``record``, ``out`` and ``resume`` (``extra``: config nodes its stamp also
    holds, as ``run_stamp``'s)."""
    cases = case_suite(cfg.cases, int(cfg.limit))
    plan = TrialPlan(int(cfg.trials), int(cfg.seed), record_mode(cfg.record))
    return cases, trial_setup(cfg), plan, RunLog(Path(cfg.out), run_stamp(cfg, cases, extra), bool(cfg.resume))


def summary_line(out: Any, episodes: Any) -> str:
    """What an evaluation entry point logs at its end: trials, cases, the folder and its summary."""
    summary = (Path(out) / "summary.csv").read_text().rstrip()
    return f"{len(episodes)} trials on {episodes['case'].nunique()} cases -> {out}\n{summary}"


def fanout(node: Any) -> Fanout:
    """Where the work of an entry point runs: its ``workers``, ``executor`` and ``ray`` (``conf/ray``)."""
    return Fanout(str(node.executor), int(node.workers), OmegaConf.to_container(node.ray, resolve=True))
