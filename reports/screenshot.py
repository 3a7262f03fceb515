"""A recording as the web viewer shows it, captured in headless Chromium: how the default layout is
checked when the recorder changes, and the README's picture of a MORE search.

    python -m reports.screenshot runs/demo/more/episode-000.rrd docs/screenshot.png [--step 0]

The recording is cut after episode step ``--step`` (``rerun rrd split``), so the viewer, which opens
at the latest time, shows that step: its state in 3-D, its heightmap and its decision's search tree;
the cut part does not carry the file's blueprint, so the recorder's default one is served beside it
(an ``.rbl`` file) -- the layout captured is the one a new recording gets.
It is served with ``python -m more.viz.view --web`` (analytics off, bound to 127.0.0.1) and opened in
the system's Chromium (Debian's ``chromium`` package) driven by Playwright, with the software
rasteriser, as a headless box has no GPU. The viewer's wasm bundle takes 30-40 s to start on a
2-core CPU, so the page is given ``--wait`` seconds before the capture.
"""

from __future__ import annotations

import argparse
import logging
import shutil
import socket
import subprocess
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from more.infra.atomic import write_bytes
from more.viz.blueprint import default_blueprint
from more.viz.telemetry import rerun_cli_env, rerun_executable
from more.viz.view import start_viewer, stop_viewer, viewer_command, web_url

log = logging.getLogger(__name__)

CHROMIUM_FLAGS = ("--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--ignore-gpu-blocklist")


def chromium() -> str | None:
    """The system's Chromium executable, or None."""
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def cut(recording: Path, step: int, folder: Path) -> Path:
    """The part of ``recording`` up to and including episode step ``step`` (static data included)."""
    subprocess.run([str(rerun_executable()), "rrd", "split", "--output-dir", str(folder), "--timeline", "episode",
                    "-t", str(step + 1), str(recording)], check=True, env=rerun_cli_env(),
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    parts = sorted(folder.glob("*.rrd"))
    if not parts:
        raise RuntimeError(f"{recording}: rerun rrd split wrote nothing (no 'episode' timeline?)")
    return parts[0]


def layout(folder: Path, application_id: str = "more") -> Path:
    """The recorder's default blueprint as an ``.rbl`` file: a cut part does not carry the file's own."""
    path = folder / "default.rbl"
    default_blueprint().save(application_id, str(path))
    return path


def capture(recording: Path, out: Path, step: int | None = 0, wait_s: float = 45.0,
            size: tuple[int, int] = (1600, 1000)) -> Path:
    """Serve ``recording`` (cut after ``step``; None: whole) in the web viewer and write a PNG of it."""
    from playwright.sync_api import sync_playwright  # noqa: PLC0415 -- optional (the dev extra)

    browser_exe = chromium()
    if browser_exe is None:
        raise FileNotFoundError("no chromium on PATH (Debian: apt-get install chromium)")
    if not recording.exists():
        raise FileNotFoundError(f"no such recording: {recording}")
    with tempfile.TemporaryDirectory() as tmp:
        shown = [recording] if step is None else [cut(recording, step, Path(tmp)), layout(Path(tmp))]
        web, grpc = free_port(), free_port()
        viewer = start_viewer(viewer_command(shown, web=True, web_port=web, grpc_port=grpc))
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=browser_exe, headless=True, args=list(CHROMIUM_FLAGS))
                page = browser.new_page(viewport={"width": size[0], "height": size[1]})
                page.goto(web_url(web, grpc), timeout=60_000)
                page.wait_for_selector("canvas", timeout=60_000)
                time.sleep(wait_s)  # the wasm viewer gives no ready signal; see the module docstring
                write_bytes(out, page.screenshot())
                browser.close()
        finally:
            stop_viewer(viewer)
    log.info("%s (step %s) -> %s", recording, step, out)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.screenshot", description=__doc__.split("\n\n")[0])
    ap.add_argument("recording", type=Path)
    ap.add_argument("out", type=Path)
    ap.add_argument("--step", type=int, default=0, help="episode step to show (-1: the whole recording)")
    ap.add_argument("--wait", type=float, default=45.0, help="seconds the viewer gets to start and draw")
    ap.add_argument("--size", default="1600x1000", help="viewport, WIDTHxHEIGHT")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    w, h = (int(v) for v in args.size.lower().split("x"))
    capture(args.recording, args.out, None if args.step < 0 else args.step, args.wait, (w, h))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
