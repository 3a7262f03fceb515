"""Issue 28's PPN study: its edge-target arrangements (``tools/edge_arrangements.py``; its report:
tests/test_report.py)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

from more.world.arrangements import EDGE
from more.world.cases import load_dir
from more.world.workspace import WORKSPACE

ROOT = Path(__file__).resolve().parents[1]
spec = importlib.util.spec_from_file_location("edge_arrangements", ROOT / "tools" / "edge_arrangements.py")
edge_arrangements = importlib.util.module_from_spec(spec)
spec.loader.exec_module(edge_arrangements)


def _edge_distance(xy) -> float:
    (x0, x1), (y0, y1) = WORKSPACE.bounds[0], WORKSPACE.bounds[1]
    return min(xy[0] - x0, x1 - xy[0], xy[1] - y0, y1 - xy[1])


def test_the_study_arrangements_are_new_and_have_their_target_by_the_edge(tmp_path):
    """Only odd arrangements after the pipeline's 30, each target's centre EDGE from a side, every
    arrangement in its own file that loads back."""
    names = edge_arrangements.write_edge_arrangements(tmp_path, n=2, skip=30)
    assert names == ["train-031", "train-033"]
    cases = load_dir(tmp_path)
    assert sorted(c.name for c in cases) == names
    for case in cases:
        d = _edge_distance(case.objects[case.target_index].position)
        assert EDGE[0] - 1e-6 <= d <= EDGE[1] + 0.02, (case.name, d)  # settling moves a block ~1 cm at most

