"""``make repro``'s provenance (``reports/repro.py``): stage times read from a clocked DVC log, the
machine's speed beside them, and the budget judged only at reference speed."""

from __future__ import annotations

import io
import sys
from pathlib import Path

import pytest

from reports import repro

LOG = """100 Running stage 'collect_grasp':
100 > python -m pipelines.collect_grasp out=runs/grasp_data
130 grasp scenes: 100%|##########| 120/120\rgrasp scenes: done
160 Running stage 'train_gpn':
160 > python -m pipelines.train_gpn
400 Stage 'gpn_eval' didn't change, skipping
460 Running stage 'report':
520 Updating lock file 'dvc.lock'
"""


def planted(tmp_path: Path, push_ms: float) -> Path:
    runs = tmp_path / "runs"
    runs.mkdir()
    (runs / "dvc.log").write_bytes(LOG.encode())
    (runs / "start").write_text("40\n")
    (runs / "speed-before.txt").write_text(f"push_ms: {push_ms} ms\nppn_state_ms: 6.4 ms\n")
    (runs / "speed-after.txt").write_text(f"push_ms: {push_ms + 1} ms\nppn_state_ms: 6.6 ms\n")
    return runs


def test_each_stage_runs_to_the_next_ones_start(tmp_path):
    stages, first, last = repro.stage_times(LOG.split("\n"))
    assert [(s.name, s.seconds, s.ran) for s in stages] == [
        ("collect_grasp", 60.0, True), ("train_gpn", 300.0, True), ("report", 60.0, True), ("gpn_eval", 0.0, False)]
    assert (first, last) == (100.0, 520.0)


@pytest.mark.parametrize("push_ms, verdict", [(30.0, "| yes |"), (40.0, "not judged (the machine ran slower")])
def test_the_report_gives_times_speed_and_a_verdict_only_at_reference_speed(tmp_path, push_ms, verdict):
    table = repro.report(planted(tmp_path, push_ms), tmp_path / "out")
    assert "| `make repro`, set-up included | 8.0 min |" in table  # 520 - 40 s
    assert "| of it: set-up | 1.0 min |" in table and "| stages run (of them skipped) | 3 (1) |" in table
    assert f"{push_ms:.1f} ms / {push_ms + 1:.1f} ms" in table and "6.4 ms / 6.6 ms" in table
    assert verdict in table
    text = (tmp_path / "out" / "REPORT.md").read_text()
    assert "| train_gpn | 300 s | ran |" in text and "| gpn_eval | 0 s | unchanged, skipped |" in text
    assert (tmp_path / "out" / "times.md").read_text() == table


def test_a_long_run_misses_the_budget(tmp_path):
    runs = planted(tmp_path, 30.0)
    (runs / "dvc.log").write_bytes((LOG + "2000 done\n").encode())
    assert "| **no** |" in repro.report(runs, tmp_path / "out")


def test_clock_echoes_and_stamps_every_line(tmp_path, monkeypatch):
    out = io.StringIO()
    monkeypatch.setattr(sys, "stdout", out)
    repro.clock(["a\n", "b\rc\n"], tmp_path / "dvc.log", now=iter([5.0, 7.0]).__next__)
    assert out.getvalue() == "a\nb\rc\n"
    assert (tmp_path / "dvc.log").read_bytes() == b"5 a\n7 b\rc\n"
