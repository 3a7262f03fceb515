"""Fan-out (more.infra.fanout) of collection and evaluation: the local process pool and a local Ray instance
give the same dataset folder as one worker, evaluation with 2 workers the same episodes as serial, a
dying worker is named and never hangs, a planner with a PPN prior pickles, and Hydra's launchers. The Ray
and launcher tests skip without their extras ([ray], [slurm], [joblib]); executor=ray without Ray says how
to install it."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
from contextlib import contextmanager
from pathlib import Path

import fanout_work
import numpy as np
import pandas as pd
import pytest
from fanout_work import setup, work
from hydra import compose, initialize_config_dir

from more.evaluation.collect import Collection, collect, shard_specs
from more.evaluation.episode import EpisodeConfig, TrialSetup
from more.evaluation.trials import RunLog, TrialPlan, evaluate
from more.infra.dispatch import WorkerDied, WorkerError
from more.infra.fanout import Fanout, RayConfig, fan_out, ray_session
from more.learning.ppn.net import build_ppn
from more.learning.ppn.prior import PPNPrior
from more.learning.ppn.store import read_shard, shard_paths
from more.planning.planners import TreePlanner
from more.search import SearchConfig
from more.world import cases
from more.world.analytic_grasp import AnalyticGrasp
from more.world.blocks import PALETTE
from more.world.cases import Case, CaseObject
from more.world.config import SimConfig
from more.world.pushes import sample_pushes
from more.world.suites import training_suite
from more.world.world import World

ROOT = Path(__file__).resolve().parents[1]
BLUE = tuple(c / 255 for c in PALETTE[0])
GREY = tuple(c / 255 for c in PALETTE[5])
TIME_COLUMNS = ["plan_s", "exec_s", "total_s"]


@contextmanager
def deadline(seconds: int):
    """Fail instead of hanging: SIGALRM raises in the test after ``seconds``."""
    def alarm(*_):
        raise TimeoutError(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


# --- collection ------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def job():
    planner = TreePlanner(budget=3, search=SearchConfig(max_depth=4, early_after=1))
    collector = TrialSetup(planner, SimConfig(), AnalyticGrasp(), AnalyticGrasp(), EpisodeConfig(max_actions=2))
    specs = shard_specs(training_suite(seed=5, n_cases=2, min_objects=5, max_objects=6), [0, 1], 1, seed=5)
    assert len(specs) == 4
    return collector, specs


@pytest.fixture(scope="module")
def serial(job, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("fan") / "serial"
    collect(Collection(out, 5), job[1], job[0], Fanout(workers=1), progress=False)
    return out


def files_equal(a: Path, b: Path) -> None:
    """Every shard's files equal (records and meta byte for byte; images as arrays: the npz zip
    entries carry their write time) and the same manifest."""
    names = [p.name for p in shard_paths(a)]
    assert names and names == [p.name for p in shard_paths(b)]
    for name in names:
        assert sorted(f.name for f in (a / name).iterdir()) == sorted(f.name for f in (b / name).iterdir())
        for f in ("records.parquet", "meta.json"):
            assert (a / name / f).read_bytes() == (b / name / f).read_bytes(), (name, f)
        sa, sb = read_shard(a / name), read_shard(b / name)
        np.testing.assert_array_equal(sa.objects, sb.objects)
        np.testing.assert_array_equal(sa.target, sb.target)
    assert (a / "manifest.json").read_bytes() == (b / "manifest.json").read_bytes()
    assert not [p for p in b.iterdir() if p.name.startswith(".")], "no temporary shard left behind"


def test_local_pool_collection_equals_serial(job, serial, tmp_path):
    out = tmp_path / "pool"
    res = collect(Collection(out, 5), job[1], job[0], Fanout("local", 2), progress=False)
    assert res["run"]["shards"] == 4 and res["run"]["workers"] == 2
    assert json.loads((serial / "manifest.json").read_text())["records"] > 0
    files_equal(serial, out)


@pytest.mark.slow  # a local Ray instance and two collections: ~1 min
@pytest.mark.xdist_group("ray")  # under make test-all's two workers, one local Ray instance at a time
def test_ray_collection_equals_serial_and_extends_a_local_folder(job, serial, tmp_path):
    ray = pytest.importorskip("ray")

    out = tmp_path / "ray"
    collect(Collection(out, 5), job[1][:1], job[0], Fanout(workers=1), progress=False)  # begun locally ...
    with deadline(240):
        res = collect(Collection(out, 5), job[1], job[0], Fanout("ray", 2), progress=False)  # ... ended on Ray
    assert res["run"]["shards"] == 3 and res["run"]["executor"] == "ray"
    assert not ray.is_initialized(), "the local Ray instance is shut down after the run"
    assert os.environ["RAY_USAGE_STATS_ENABLED"] == "0"
    files_equal(serial, out)


# --- dying workers ---------------------------------------------------------------------------------

def test_dead_local_worker_names_the_item_and_errors_surface():
    with deadline(30):
        assert sorted(r for _, r in fan_out(work, [0, 1, 2, 4], setup, (10,), workers=2)) == [10, 11, 12, 14]
        with pytest.raises(WorkerDied, match=r"work item item-3: worker process \d+ died \(exit code 9\)") as e:
            list(fan_out(work, [0, 1, 2, 3, 4], setup, (10,), workers=2, name=lambda x: f"item-{x}"))
        assert e.value.name == "item-3"
        with pytest.raises(KeyError) as e:  # an exception in the work comes back as itself, item named
            list(fan_out(work, [0, 5], setup, (10,), workers=2, name=lambda x: f"item-{x}"))
        assert "in work item item-5" in e.value.__notes__[0]
        with pytest.raises(WorkerError, match="failed to set up"):
            list(fan_out(work, [0, 1], setup, ("not an int", "extra"), workers=2))


@pytest.mark.slow  # starts a local Ray instance: 10-60 s
@pytest.mark.xdist_group("ray")  # under make test-all's two workers, one local Ray instance at a time
def test_dead_ray_actor_names_the_item():
    pytest.importorskip("ray")
    from ray import cloudpickle  # noqa: PLC0415 -- Ray's own copy pickles what it sends

    cloudpickle.register_pickle_by_value(fanout_work)  # Ray's workers cannot import the tests
    try:
        with deadline(60), ray_session(RayConfig(), workers=2) as ray:  # one instance; fan_out reuses it
            with pytest.raises(WorkerDied, match="work item item-3: its Ray actor died") as e:
                list(fan_out(work, [0, 1, 3, 4], setup, (10,), workers=2, executor="ray",
                             name=lambda x: f"item-{x}"))
            assert e.value.name == "item-3"
            with pytest.raises(KeyError) as e:
                list(fan_out(work, [0, 5], setup, (10,), workers=2, executor="ray", name=lambda x: f"item-{x}"))
            assert "in work item item-5" in e.value.__notes__[0]
            with pytest.raises(WorkerError, match="failed to set up"):
                list(fan_out(work, [0], setup, ("one", "too many"), workers=1, executor="ray"))
            assert ray.is_initialized(), "a caller's Ray session is left as it was"
        assert not ray.is_initialized()
    finally:
        cloudpickle.unregister_pickle_by_value(fanout_work)


def test_executor_ray_without_ray_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` raises ImportError, as without the extra
    monkeypatch.setenv("RAY_USAGE_STATS_ENABLED", "0")  # ray_session sets it; restored afterwards
    hint = r"executor=ray needs Ray: pip install -e '\.\[ray\]' \(or make setup\)"
    with pytest.raises(ImportError, match=hint):
        list(fan_out(work, [0, 1], setup, (10,), workers=2, executor="ray"))
    with pytest.raises(ImportError, match=hint), ray_session(RayConfig()):
        pass
    assert sorted(r for _, r in fan_out(work, [0, 1], setup, (10,), workers=1)) == [10, 11], "local needs no Ray"


# --- evaluation ------------------------------------------------------------------------------------

def _cases() -> list[Case]:
    boxed = Case((CaseObject("cube", BLUE, (0.5, 0.0, 0.0235), (0, 0, 0)),
                  CaseObject("cube", GREY, (0.5, 0.0475, 0.0235), (0, 0, 0)),
                  CaseObject("cube", GREY, (0.5, -0.0475, 0.0235), (0, 0, 0)),
                  CaseObject("cube", GREY, (0.5475, 0.0, 0.0235), (0, 0, 0))), name="boxed")
    easy = Case((CaseObject("rect", BLUE, (0.45, 0.05, 0.0235), (0, 0, 0.3)),
                 CaseObject("cylinder", GREY, (0.6, -0.1, 0.0235), (0, 0, 0))), name="easy")
    return [boxed, easy]


def test_evaluation_with_two_workers_equals_serial(tmp_path):
    planner = TreePlanner(budget=3, search=SearchConfig(max_depth=4))
    setup = TrialSetup(planner, SimConfig(), AnalyticGrasp(), episode=EpisodeConfig(max_actions=3))
    plan = TrialPlan(trials=2, seed=0, record="first")
    serial = evaluate(_cases(), setup, plan, RunLog(tmp_path / "serial"))
    with deadline(120):
        parallel = evaluate(_cases(), setup, plan, RunLog(tmp_path / "pool"), Fanout("local", 2))
    assert len(serial) == 4 and serial["num_pushes"].sum() >= 1, "the boxed target needs a push"
    read = [pd.read_csv(tmp_path / d / "episodes.csv").drop(columns=TIME_COLUMNS) for d in ("serial", "pool")]
    pd.testing.assert_frame_equal(*read)
    pd.testing.assert_frame_equal(serial.drop(columns=TIME_COLUMNS), parallel.drop(columns=TIME_COLUMNS))
    assert sorted(p.name for p in (tmp_path / "pool").glob("*.rrd")) == ["boxed-t0.rrd", "easy-t0.rrd"]
    assert all(p.stat().st_size > 1000 for p in (tmp_path / "pool").glob("*.rrd"))
    assert len((tmp_path / "pool" / "episodes.jsonl").read_text().splitlines()) == 1 + 4  # the stamp, 4 trials
    assert not list((tmp_path / "pool").glob(".*"))


def test_planner_with_a_ppn_prior_pickles_to_workers():
    torch = pytest.importorskip("torch")
    torch.manual_seed(0)
    prior = PPNPrior(model=build_ppn("ppn_state", width=8, fpn_channels=8, input_size=64))
    planner = TreePlanner(name="more", budget=3, prior=prior)
    copy = pickle.loads(pickle.dumps(planner))
    with World() as world:
        world.load(_cases()[0])
        obs = world.observe()
    pushes = sample_pushes(obs, np.random.default_rng(0))
    assert pushes
    np.testing.assert_array_equal(planner.prior.score(obs, pushes), copy.prior.score(obs, pushes))


# --- Hydra launchers -------------------------------------------------------------------------------

PLUGINS = {"JoblibLauncher": "hydra_plugins.hydra_joblib_launcher",      # the [joblib] extra
           "SlurmLauncher": "hydra_plugins.hydra_submitit_launcher"}     # the [slurm] extra


@pytest.mark.parametrize("overrides, target", [
    (["hydra/launcher=joblib", "hydra.launcher.n_jobs=2"], "JoblibLauncher"),
    (["+launcher=joblib"], "JoblibLauncher"),
    (["hydra/launcher=submitit_slurm", "hydra.launcher.partition=p"], "SlurmLauncher"),
    (["+launcher=slurm"], "SlurmLauncher"),
])
def test_launchers_compose(overrides, target):
    pytest.importorskip(PLUGINS[target])
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for name in ("evaluate", "collect_push"):
            cfg = compose(name, overrides=[*overrides, "executor=ray", "ray=cluster"], return_hydra_config=True)
            assert cfg.hydra.launcher._target_.endswith(target)
            assert cfg.executor == "ray" and cfg.ray.address == "auto"


def test_joblib_multirun_runs_two_jobs(tmp_path):
    pytest.importorskip(PLUGINS["JoblibLauncher"])
    folder = tmp_path / "cases"
    folder.mkdir()
    cases.save(_cases()[1], folder / "easy.txt")
    env = dict(os.environ, CI="1")
    r = subprocess.run([sys.executable, "-m", "pipelines.evaluate", "-m", "hydra/launcher=joblib",
                        "hydra.launcher.n_jobs=2", "seed=0,1", "planner.budget=2", "cases=dir",
                        f"cases.path={folder}", "trials=1", "record=none", f"out={tmp_path}/out/s${{seed}}",
                        "grasp@grasp.execution=analytic", "grasp@grasp.planning=analytic",
                        f"hydra.sweep.dir={tmp_path / 'mr'}"], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "Joblib.Parallel(n_jobs=2" in r.stdout + r.stderr
    seeds = {int(pd.read_csv(tmp_path / "out" / f"s{s}" / "episodes.csv").loc[0, "seed"]) for s in (0, 1)}
    assert len(seeds) == 2, "one job per run seed"
    assert (tmp_path / "mr" / "0").is_dir() and (tmp_path / "mr" / "1").is_dir()
