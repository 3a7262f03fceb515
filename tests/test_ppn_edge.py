"""Issue 28's PPN study: its edge-target arrangements (``tools/edge_arrangements.py``) and its report
(``reports/ppn_edge.py``)."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pandas as pd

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
    block in its own file that loads back."""
    names = edge_arrangements.write_edge_arrangements(tmp_path, n=2, skip=30)
    assert names == ["train-031", "train-033"]
    cases = load_dir(tmp_path)
    assert sorted(c.name for c in cases) == names
    for case in cases:
        d = _edge_distance(case.objects[case.target_index].position)
        assert EDGE[0] - 1e-6 <= d <= EDGE[1] + 0.02, (case.name, d)  # settling moves a block ~1 cm at most


def _run(folder: Path, planner: str, budget: int, completed: list[int]) -> None:
    folder.mkdir(parents=True)
    rows = [dict(case=f"c{i}", trial=0, seed=i, planner=planner, budget=budget, completed=c, num_actions=2 if c else 15,
                 num_pushes=1 if c else 15, grasp_attempts=int(c), grasp_successes=int(c), plan_s=0.1, exec_s=0.1,
                 total_s=0.2, reason="grasped" if c else "action_cap") for i, c in enumerate(completed)]
    pd.DataFrame(rows).to_csv(folder / "episodes.csv", index=False)
    pd.DataFrame([dict(planner=planner, budget=budget, cases=len(rows), trials=1,
                       actions_per_case=2.0, time_s=0.2, completion=sum(completed) / len(completed),
                       grasp_success=1.0)]).to_csv(folder / "summary.csv", index=False)


def test_the_report_sets_each_pipeline_run_beside_the_studys(tmp_path, monkeypatch):
    """A row per network and run, the unsolved cases named, every case counted."""
    from reports.ppn_edge import main

    monkeypatch.chdir(tmp_path)
    _run(tmp_path / "runs/evaluate/hard/ppn-0", "ppn", 0, [1, 0])
    _run(tmp_path / "study/eval/hard/ppn-0", "ppn", 0, [1, 1])
    main("study", "out")
    text = (tmp_path / "out" / "REPORT.md").read_text()
    assert "| hard | PPN | pipeline | 2.00 | 16.00 | 50.0% | c1 | 2 x 1 |" in text, text
    assert "| hard | PPN | + edge data | 2.00 | 2.00 | 100.0% | none | 2 x 1 |" in text
    assert "| simple |" not in text  # no run of that suite: no row
