"""The screenshot script (reports/screenshot.py) end to end: a real demo recording served by the web
viewer, captured in headless Chromium. Runs where Debian's chromium and Playwright are installed
(``make setup`` installs Playwright; CI without Chromium skips it)."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from reports.screenshot import chromium

ROOT = Path(__file__).resolve().parents[1]
VIRIDIS_0 = (68, 1, 84)  # the height colormap at the table: the heightmap view is drawn


@pytest.mark.skipif(chromium() is None, reason="no chromium on PATH (Debian: apt-get install chromium)")
def test_screenshot_shows_the_default_layout(tmp_path):
    pytest.importorskip("playwright")
    import cv2

    from tests.test_demo import env, run_demo

    run_demo(tmp_path / "demo", "seed=1", "planner.budget=3", "episode.max_actions=2")
    out = tmp_path / "shot.png"
    subprocess.run([sys.executable, "-m", "reports.screenshot", str(tmp_path / "demo" / "episode-000.rrd"), str(out),
                    "--step", "0", "--wait", "30", "--size", "1200x800"], cwd=ROOT, env=env(), check=True, timeout=300)
    image = cv2.imread(str(out))[..., ::-1].astype(int)
    assert image.shape == (800, 1200, 3)
    share = (np.abs(image - VIRIDIS_0).sum(-1) < 12).mean()
    assert share > 0.01, f"no heightmap in the capture ({share:.4f} of the pixels)"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 500  # drawn views, not an empty page
    shutil.rmtree(tmp_path / "demo")
