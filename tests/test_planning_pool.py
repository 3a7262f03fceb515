"""The parallel search on real PyBullet planning workers (``planner.workers``): a worker's transition
is the serial model's bit for bit, a killed worker is replaced and its job re-run (same tree), and a
pool out of retries fails the decision with ``WorkerDied`` instead of hanging."""

from __future__ import annotations

import os
import signal

import numpy as np
import pytest

from more.infra.dispatch import WorkerDied
from more.planning.model import PlanningModel
from more.planning.planners import TreePlanner
from more.planning.pool import SimulationPool, WorkerSpec
from more.search import SearchConfig, rules
from more.world.analytic_grasp import AnalyticGrasp
from more.world.arrangements import generate_suite
from more.world.world import World

CASE = generate_suite(0, 1, "adversarial")[0]
SEARCH = SearchConfig(budget=12, max_depth=3, early_stop=False)
GRASP = AnalyticGrasp()  # one evaluator for the run, as an evaluation holds it (the pool is kept while it is)


@pytest.fixture(scope="module")
def worlds():
    with World() as execution, World() as planning:
        execution.load(CASE)
        planning.load(CASE)
        yield execution, planning


def decide(planner: TreePlanner, worlds, seed: int = 0):
    execution, planning = worlds
    rng = np.random.default_rng(seed)
    model = PlanningModel(planning, GRASP, rng)
    return planner.plan(model, execution.snapshot(), rng), model


def tree(res) -> list[tuple]:
    return [(n.uid, n.action, n.visits, tuple(n.returns)) for n in res.root.iter_nodes()]


def test_a_workers_transition_is_the_serial_models(worlds):
    execution, planning = worlds
    model = PlanningModel(planning, AnalyticGrasp(), np.random.default_rng(0))
    root = model.root(execution.snapshot())
    pushes = model.actions(root.state)[:3]
    serial = [model.step(root.state, p) for p in pushes]
    with SimulationPool(WorkerSpec(planning.config, AnalyticGrasp(), model.sampler, model.terminal_threshold),
                        2) as pool:
        pooled = pool.run(planning.scene(), [(root.state.snapshot, p, 7, True) for p in pushes])
    for a, b in zip(serial, pooled, strict=True):
        assert a.valid == b.valid and a.reward == b.reward and a.graspable == b.graspable
        if a.valid:
            np.testing.assert_array_equal(a.state.snapshot.state, b.state.snapshot.state)
            np.testing.assert_array_equal(a.observation.seg, b.observation.seg)
            assert b.state.candidates is not None and (b.graspable or len(b.state.candidates) > 0)


def test_parallel_decisions_are_deterministic_and_start_the_workers_once(worlds):
    planner = TreePlanner(budget=12, search=SEARCH, workers=2)
    try:
        first, model = decide(planner, worlds)
        pool = planner.pool_for(model)
        pids = pool.pids
        again, later = decide(planner, worlds)
        assert planner.pool_for(later) is pool and pool.pids == pids, "one pool for the whole run"
        assert tree(first) == tree(again) and first.action == again.action
        assert first.stats.iterations == 12 and model.simulated == first.stats.simulations
        for n in first.root.iter_nodes():
            assert n.visits == len(n.returns) and n.inflight == 0 and n.pending == 0
    finally:
        planner.close()


def test_a_killed_worker_is_replaced_and_the_tree_is_unchanged(worlds, monkeypatch):
    planner = TreePlanner(budget=12, search=SEARCH, workers=2)
    try:
        reference, model = decide(planner, worlds)
        pool = planner.pool_for(model)
        calls = {"n": 0}
        real_submit = SimulationPool.submit

        def submit_and_kill(self, scene, job):
            calls["n"] += 1
            if calls["n"] == 5:  # mid-search: the worker that takes the fifth job dies right after
                armed = [True]
                for worker in self._dispatch.processes:
                    def send_then_die(msg, worker=worker, original=worker.conn.send):
                        original(msg)
                        if armed.pop() if armed else False:
                            os.kill(worker.proc.pid, signal.SIGKILL)
                    worker.conn.send = send_then_die
            return real_submit(self, scene, job)

        monkeypatch.setattr(SimulationPool, "submit", submit_and_kill)
        killed, later = decide(planner, worlds)
        assert planner.pool_for(later) is pool and pool.restarts == 1 and calls["n"] > 5
        assert tree(killed) == tree(reference) and killed.action == reference.action
    finally:
        planner.close()


def test_out_of_retries_fails_the_decision_cleanly(worlds):
    execution, planning = worlds
    spec = WorkerSpec(planning.config, AnalyticGrasp(), PlanningModel(planning, AnalyticGrasp(),
                                                                      np.random.default_rng(0)).sampler, 1.0)
    with SimulationPool(spec, 2, retries=0) as pool:
        model = PlanningModel(planning, AnalyticGrasp(), np.random.default_rng(0))
        root = model.root(execution.snapshot())
        push = model.actions(root.state)[0]
        os.kill(pool.pids[1], signal.SIGKILL)
        with pytest.raises(WorkerDied, match="died .*0 retries allowed"):
            pool.run(planning.scene(), [(root.state.snapshot, push, 0, True)] * 2)
        # the pool is whole again: the next batch runs on fresh workers
        out = pool.run(planning.scene(), [(root.state.snapshot, push, 0, True)] * 2)
        assert len(out) == 2 and out[0].reward == out[1].reward


def test_a_job_that_raises_reports_the_workers_traceback(worlds):
    _, planning = worlds
    with SimulationPool(WorkerSpec(planning.config, AnalyticGrasp(), PlanningModel(
            planning, AnalyticGrasp(), np.random.default_rng(0)).sampler, 1.0), 1) as pool:
        with pytest.raises(Exception) as e:  # the job's own exception, the worker's traceback noted
            pool.run(planning.scene(), [(None, "not a push", 0, True)])
        assert "worker traceback:\nTraceback" in "".join(getattr(e.value, "__notes__", []))


def test_workers_config_composes_and_validates():
    from hydra import compose, initialize_config_dir  # noqa: PLC0415
    from hydra.utils import instantiate  # noqa: PLC0415

    from pipelines.evaluate import CONF  # noqa: PLC0415

    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        for planner in ("mcts", "more"):
            cfg = compose("evaluate", overrides=[f"planner={planner}", "planner.workers=4", "~planner.prior"]
                          if planner == "more" else [f"planner={planner}", "planner.workers=4"])
            assert instantiate(cfg.planner).workers == 4
    with pytest.raises(ValueError, match="planner.workers"):
        TreePlanner(workers=0)


def test_evaluate_cli_with_planning_workers_decides_as_one_worker(tmp_path):
    """``planner.workers=2`` end to end through the Hydra entry point (spawned workers import the
    entry point's module) plays the first decision exactly as ``planner.workers=1``. By design (the
    driver's docstring; a worker's transition is the serial model's, above): at depth 1 every
    iteration simulates one root push, MCTS expands the root's candidates in the sampled order
    before it selects, and the early stop and the final choice see the answers in request order, so
    two workers simulate, score and choose the same pushes as one. (Past the first decision the two
    differ: a pooled transition draws a shuffle seed from the episode's generator.)"""
    import subprocess  # noqa: PLC0415
    import sys  # noqa: PLC0415

    import pandas as pd  # noqa: PLC0415

    from more.world.cases import save  # noqa: PLC0415
    from pipelines.evaluate import CONF  # noqa: PLC0415

    folder = tmp_path / "cases"
    folder.mkdir()
    save(CASE, folder / "case.txt")
    env = {**os.environ, "CI": "1", "DVC_NO_ANALYTICS": "1"}
    played = {}
    for workers in (1, 2):
        out = tmp_path / f"workers-{workers}"
        cmd = [sys.executable, "-m", "pipelines.evaluate", "planner=mcts", "planner.budget=4",
               f"planner.workers={workers}", "planner.search.max_depth=1", "cases=dir", f"cases.path={folder}",
               "trials=1", "episode.max_actions=1", "record=none", f"out={out}", "grasp@grasp.execution=analytic",
               "grasp@grasp.planning=analytic"]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=os.path.dirname(CONF), env=env, timeout=600)
        assert r.returncode == 0, r.stderr[-2000:]
        played[workers] = pd.read_csv(out / "episodes.csv").drop(columns=["plan_s", "exec_s", "total_s"])
    one, two = played[1], played[2]
    assert len(two) == 1 and two["decisions"].iloc[0] == 1 and two["simulations"].iloc[0] > 0
    assert two["actions"].iloc[0].startswith("p "), two["actions"].iloc[0]
    pd.testing.assert_frame_equal(two, one)  # the same push, reason, counts and transitions simulated


def test_the_prior_in_a_worker_gives_the_values_of_the_searching_process(worlds):
    """MORE in parallel: the workers score the states they simulate (the PPN travels in the spec),
    with the values the searching process's prior gives the same observation and candidates; the
    searching process then scores only the root."""
    import torch  # noqa: PLC0415
    from fanout_work import CountingPrior  # noqa: PLC0415

    from more.learning.ppn.net import build_ppn  # noqa: PLC0415
    from more.learning.ppn.prior import PPNPrior  # noqa: PLC0415

    torch.manual_seed(0)
    prior = PPNPrior(model=build_ppn("ppn_state", width=8, fpn_channels=8, input_size=64))
    execution, planning = worlds
    model = PlanningModel(planning, GRASP, np.random.default_rng(0))
    root = model.root(execution.snapshot())
    pushes = model.actions(root.state)[:3]
    spec = WorkerSpec(planning.config, GRASP, model.sampler, model.terminal_threshold, prior)
    with SimulationPool(spec, 2) as pool:
        steps = pool.run(planning.scene(), [(root.state.snapshot, p, 7, True) for p in pushes])
    scored = [s for s in steps if s.valid and s.state.candidates]
    assert scored, "some pushes lead to states with candidates"
    for s in scored:
        assert s.priors is not None and len(s.priors) == len(s.state.candidates)
        here = prior.score(s.observation, list(s.state.candidates))
        np.testing.assert_allclose(s.priors, here, rtol=0, atol=1e-5)

    counting = CountingPrior(prior)
    more = SearchConfig(budget=12, rules=rules.MORE, max_depth=2, early_stop=False)
    planner = TreePlanner(name="more", budget=12, search=more, prior=counting, workers=2)
    try:
        res, _ = decide(planner, worlds)
    finally:
        planner.close()
    assert counting.calls == 1, "only the root is scored in the searching process"
    assert res.stats.iterations == 12 and any(c.prior > 0 for c in res.root.children.values())
