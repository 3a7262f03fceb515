"""Messages go through ``logging``: a Hydra entry point's land in its run log (``<out>/.hydra-run/<job>.log``,
``hydra.run.dir`` in ``conf/<stage>.yaml``) as well as on the console, and ``python -m more.bench`` keeps its
contract: the ``name: value unit`` result lines alone on stdout, its progress logged to stderr."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "CI": "1"}


def test_an_entry_points_messages_land_in_its_hydra_run_log(tmp_path):
    out = tmp_path / "grasp_data"
    r = subprocess.run([sys.executable, "-m", "pipelines.collect_grasp", "scenes=1", "workers=1", "collect.objects=3",
                        "collect.trials=2", f"out={out}"], cwd=ROOT, env=ENV, capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0, (r.stdout + r.stderr)[-3000:]
    m = json.loads((out / "manifest.json").read_text())
    line = f"{m['scenes']} scenes, {m['executed']} grasps ({m['successes']} successes), {m['labels']} labels -> {out}"
    log = out / ".hydra-run" / "collect_grasp.log"
    assert log.is_file(), sorted(p.name for p in (out / ".hydra-run").iterdir())
    text = log.read_text()
    assert re.search(r"\]\[INFO\] - " + re.escape(line) + "$", text, re.M), text  # Hydra's file format
    assert line in r.stdout, "and on the console"


def test_bench_results_alone_on_stdout_progress_logged_to_stderr():
    r = subprocess.run([sys.executable, "-m", "more.bench", "--only", "snapshot_restore_ms"], cwd=ROOT, env=ENV,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-3000:]
    assert re.fullmatch(r"snapshot_restore_ms: \d+\.\d{3} ms\n", r.stdout), r.stdout
    assert re.search(r"^\[bench\] snapshot_restore_ms on \d+ scenes \.\.\.$", r.stderr, re.M), r.stderr
