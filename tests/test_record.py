"""Tests of more.viz: a synthetic episode and search tree written to .rrd, checked by rerun's CLI."""

from __future__ import annotations

import inspect
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from more.viz import (
    NullRecorder,
    Recorder,
    TreeNode,
    default_blueprint,
    grasp_strips,
    layout_tree,
    make_recorder,
    rc_to_xy,
    rerun_cli_env,
)
from more.world.observation import Observation

RERUN = Path(sys.executable).parent / "rerun"


def _rerun(*args: str) -> subprocess.CompletedProcess[str]:
    if not RERUN.exists():
        pytest.skip(f"no rerun executable at {RERUN}")
    return subprocess.run(
        [str(RERUN), *args], capture_output=True, text=True, timeout=120, env=rerun_cli_env(), check=False
    )


def _observation(shift: int = 0) -> Observation:
    h = w = 224
    color = np.zeros((h, w, 3), np.uint8)
    height = np.zeros((h, w), np.float32)
    seg = np.zeros((h, w), np.int32)
    blocks = [(60 + shift, 60, (200, 30, 30)), (100, 120 + shift, (30, 200, 30)), (150, 80, (30, 30, 200))]
    for label, (r, c, rgb) in enumerate(blocks, start=1):
        seg[r : r + 20, c : c + 20] = label
        color[r : r + 20, c : c + 20] = rgb
        height[r : r + 20, c : c + 20] = 0.02 * label
    return Observation(color=color, height=height, seg=seg, target_label=1)


def _tree() -> list:
    nodes: list = [
        TreeNode(id=0, visits=10, value=0.5, chosen=True),
        {
            "id": 1,
            "parent": 0,
            "visits": 6,
            "value": 0.7,
            "reward": 0.1,
            "action": ((70, 40), (70, 90)),
            "chosen": True,
        },
        {"id": 2, "parent": 0, "visits": 3, "value": 0.2, "reward": 0.0, "action": ((110, 100), (110, 150))},
        {"id": 3, "parent": 0, "visits": 1, "value": None, "action": ((160, 60), (120, 60))},
    ]

    class Obj:  # attribute-style node
        def __init__(self, **kw):
            self.__dict__.update(kw)

    nodes.append(Obj(id=4, parent=1, visits=4, value=0.8, action=((70, 50), (90, 50)), chosen=True))
    nodes.append(Obj(id=5, parent=1, visits=2, value=0.4, action=((100, 130), (60, 130))))
    return nodes


def _write_episode(path: Path) -> None:
    with Recorder(path) as rec:
        for step in range(3):
            obs = _observation(shift=5 * step)
            rec.log_observation(obs, step)
            rec.log_push((70, 40 + step), (70, 90), step)
            rec.log_scalars(step, q=0.1 * step, plan_s=0.25, success=step == 2, skipped=None)
            rec.log_text("episode/text/log", f"step {step}", step, markdown=True)
            rec.log_tree_nodes(step, _tree(), state=obs, extra_times={"episode": step})
        rec.log_grasp((70, 70), math.pi / 2, 3, success=True)
        rec.log_grasp((110, 130), 0.0, 4, success=None)
        rec.log_tree_nodes(5, [])  # an empty tree clears the drawing


def test_recording_writes_verified_rrd(tmp_path: Path) -> None:
    path = tmp_path / "sub" / "episode.rrd"
    _write_episode(path)
    assert path.exists()
    assert path.stat().st_size > 20_000  # three 224x224 observations at least
    result = _rerun("rrd", "verify", str(path))
    assert result.returncode == 0, result.stdout + result.stderr


def test_recording_round_trips_entities(tmp_path: Path) -> None:
    path = tmp_path / "episode.rrd"
    _write_episode(path)

    printed = _rerun("rrd", "print", "-v", str(path))
    assert printed.returncode == 0, printed.stderr
    for entity in (
        "episode/obs/color",
        "episode/obs/seg",
        "episode/obs/actions/push",
        "search/tree/nodes",
        "search/state/actions",
        "episode/scalars/q",
    ):
        assert entity in printed.stdout, entity

    from rerun.chunk import RrdReader

    reader = RrdReader(path)
    assert len(reader.recordings()) == 1
    assert len(reader.blueprints()) == 1  # the default blueprint travels in the file
    chunks = list(reader.stream())
    entities = {c.entity_path.lstrip("/") for c in chunks}
    expected = {
        "episode/obs",
        "episode/obs/color",
        "episode/obs/height",
        "episode/obs/seg",
        "episode/obs/target",
        "episode/obs/actions",
        "episode/obs/actions/push",
        "episode/obs/actions/grasp",
        "episode/scalars/q",
        "episode/scalars/plan_s",
        "episode/scalars/success",
        "episode/text/log",
        "search/tree/nodes",
        "search/tree/links",
        "search/state/color",
        "search/state/actions",
    }
    assert expected <= entities, expected - entities
    assert "episode/scalars/skipped" not in entities
    timelines = {
        t for c in chunks if c.entity_path.lstrip("/") == "search/tree/nodes" for t in c.timeline_names
    }
    assert {"search", "episode"} <= timelines
    push_timelines = {
        t for c in chunks if c.entity_path.lstrip("/") == "episode/obs/actions/push" for t in c.timeline_names
    }
    assert "episode" in push_timelines and "search" not in push_timelines


def test_null_recorder_writes_nothing_and_matches_api(tmp_path: Path) -> None:
    path = tmp_path / "off.rrd"
    rec = make_recorder(None)
    assert isinstance(rec, NullRecorder) and not rec.enabled
    with NullRecorder(path) as off:
        off.log_observation(None, 0)
        off.log_push((0, 0), (1, 1), 0)
        off.log_grasp((0, 0), 0.0, 0, False, "episode", "episode/obs/actions/grasp")
        off.log_scalars(0, q=1.0)
        off.log_text("episode/text/x", "x", 0)
        off.log_tree_nodes(0, [{"id": 0}])
        off.clear("episode/obs", 0)
    assert list(tmp_path.iterdir()) == []

    public = {n for n, _ in inspect.getmembers(Recorder, inspect.isfunction) if not n.startswith("_")}
    null_public = {
        n for n, _ in inspect.getmembers(NullRecorder, inspect.isfunction) if not n.startswith("_")
    }
    assert public == null_public

    # Recording off costs nothing: every call runs the one empty method and nothing else, no Python
    # function below it and no builtin (the profiler sees each call and each C call made).
    ran: list[str] = []

    def profile(frame, event, arg) -> None:
        if event == "call":
            ran.append(frame.f_code.co_qualname)
        elif event == "c_call":
            ran.append(getattr(arg, "__qualname__", repr(arg)))

    sys.setprofile(profile)
    try:
        for i in range(1_000):
            rec.log_push((0, 0), (1, 1), i)
            rec.log_scalars(i, q=1.0)
            rec.log_observation(None, i)
    finally:
        sys.setprofile(None)
    assert ran[-1] == "setprofile"  # the profiler's own switch-off, the last thing it saw
    assert ran[:-1] == ["NullRecorder._ignore"] * 3_000, sorted(set(ran[:-1]))


def test_import_is_cheap_and_null_recorder_never_imports_rerun() -> None:
    code = (
        "import sys, more.viz as r\n"
        "n = r.make_recorder(None); n.log_scalars(0, q=1.0); n.close()\n"
        "assert 'rerun' not in sys.modules, 'rerun imported'\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False
    )
    assert result.returncode == 0, result.stderr


def test_analytics_env_is_disabled() -> None:
    env = rerun_cli_env()
    assert "CI" in env and "FORCE_RERUN_ANALYTICS" not in env
    default_blueprint()  # importing rerun through the module sets the process environment too
    import os

    assert "CI" in os.environ and "FORCE_RERUN_ANALYTICS" not in os.environ


def test_geometry_helpers() -> None:
    assert rc_to_xy((3, 7)).tolist() == [7.0, 3.0]
    # closing axis along +row (angle pi/2): pads stacked vertically in rerun space (x = col constant)
    pad_a, pad_b, jaw = grasp_strips((100, 50), math.pi / 2)
    assert np.allclose(jaw[:, 0], 50) and np.allclose(sorted(jaw[:, 1]), [76, 124])
    assert np.allclose(pad_a[0], pad_a[-1]) and pad_a.shape == (5, 2)
    assert np.isclose(np.ptp(pad_a[:, 0]), 11.0) and np.isclose(np.ptp(pad_a[:, 1]), 7.5)

    lay = layout_tree(_tree())
    ids = [n.id for n in lay.nodes]
    y = dict(zip(ids, lay.xy[:, 1], strict=True))
    x = dict(zip(ids, lay.xy[:, 0], strict=True))
    assert lay.depth.tolist() == [0, 1, 1, 1, 2, 2]
    assert x[0] < x[1] == x[2] == x[3] < x[4]
    assert y[4] < y[5] < y[2] < y[3] and y[1] == (y[4] + y[5]) / 2
    with pytest.raises(ValueError):
        layout_tree([{"id": 1}, {"id": 1}])
    cyc = layout_tree([{"id": "a", "parent": "b"}, {"id": "b", "parent": "a"}])
    assert np.isfinite(cyc.xy).all()


def test_tree_labels_carry_the_prior_when_given(tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    path = tmp_path / "more.rrd"
    nodes = [{"id": "r", "visits": 3}, {"id": "r.0", "parent": "r", "visits": 2, "value": 0.6, "prior": 0.75,
                                        "action": ((70, 40), (70, 90))},
             {"id": "r.1", "parent": "r", "visits": 1, "value": 0.1, "action": ((90, 40), (90, 90))}]
    with Recorder(path) as rec:
        rec.log_tree_nodes(0, nodes, state=_observation())
    labels = {}
    for chunk in RrdReader(path).stream():
        entity = chunk.entity_path.lstrip("/")
        if entity in ("search/tree/nodes", "search/state/actions"):
            table = chunk.to_record_batch()
            column = next(c for c in table.column_names if c.endswith(":labels"))
            labels[entity] = table.column(column).to_pylist()[0]
    assert labels["search/tree/nodes"] == ["r N=3 Q=-", "r.0 N=2 Q=0.6 P=0.75", "r.1 N=1 Q=0.1"]
    assert labels["search/state/actions"] == ["N=2 Q=0.6 P=0.75", "N=1 Q=0.1"]
