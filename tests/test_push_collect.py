"""PPN data collection through the real CLI: 2 workers, a killed run resumed, identical datasets."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from more.learning.ppn.store import read_shard, shard_paths

ROOT = Path(__file__).resolve().parents[1]
TINY = ["cases.n_cases=3", "cases.min_objects=5", "cases.max_objects=6", "switches=[0,1]", "planner.budget=12",
        "planner.search.early_after=4", "seed=5"]


def command(out: Path, workers: int, *extra: str) -> list[str]:
    return [sys.executable, "-m", "pipelines.collect_push", f"out={out}", f"workers={workers}", *TINY, *extra]


def run(out: Path, workers: int, *extra: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "CI": "1"}
    return subprocess.run(command(out, workers, *extra), cwd=ROOT, capture_output=True, text=True, timeout=600,
                          env=env)


@pytest.fixture(scope="module")
def parallel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("push") / "parallel"
    res = run(out, 2)
    assert res.returncode == 0, res.stderr
    assert "transitions" in res.stdout and "per min" in res.stdout
    return out


def same_dataset(a: Path, b: Path) -> None:
    names = [p.name for p in shard_paths(a)]
    assert names == [p.name for p in shard_paths(b)]
    for name in names:
        sa, sb = read_shard(a / name), read_shard(b / name)
        pd.testing.assert_frame_equal(sa.records, sb.records)
        np.testing.assert_array_equal(sa.objects, sb.objects)
        np.testing.assert_array_equal(sa.target, sb.target)
        assert sa.meta == sb.meta
    assert json.loads((a / "manifest.json").read_text()) == json.loads((b / "manifest.json").read_text())


def test_parallel_collection_writes_trees(parallel):
    m = json.loads((parallel / "manifest.json").read_text())
    assert m["shards"] == 6 and m["records"] > 0 and m["decisions"] >= 1
    shard = read_shard(next(p for p in shard_paths(parallel) if read_shard(p).meta["decisions"]))
    r = shard.records
    assert r["label"].between(0, 1.2).all() and (r["visits"] >= 1).all()
    assert (r["depth"] == 0).any() and r["depth"].max() < 4  # parents above the depth limit only
    assert shard.meta["case"].endswith(f"-s{shard.meta['switch']}")
    assert not (parallel / "throughput.json").exists()  # timings stay out of the dataset
    throughput = json.loads(parallel.with_name("parallel.stats.json").read_text())
    assert throughput["workers"] == 2 and throughput["records"] == m["records"]


def test_killed_serial_collection_resumes_to_the_same_dataset(parallel, tmp_path):
    out = tmp_path / "serial"
    proc = subprocess.Popen(command(out, 1), cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            env={**os.environ, "CI": "1"}, start_new_session=True)
    try:
        for _ in range(3000):  # at most 5 minutes of 0.1 s polls
            if shard_paths(out) or proc.poll() is not None:
                break
            time.sleep(0.1)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    partial = len(shard_paths(out))
    assert 1 <= partial < 6, "the kill should land mid-collection"
    res = run(out, 1)
    assert res.returncode == 0, res.stderr
    assert f"this run: {6 - partial} shards" in res.stdout  # only the missing ones ran
    same_dataset(parallel, out)


def test_other_settings_refuse_the_folder(parallel):
    res = run(parallel, 1, "planner.budget=13")
    assert res.returncode != 0 and "collected with other settings" in res.stderr
