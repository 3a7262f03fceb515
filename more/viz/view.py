"""Open recordings in rerun's viewer with its usage analytics off and, for the web viewer, bound to
127.0.0.1 (rerun's own default is every interface).

    python -m more.viz.view runs/demo/more/episode-000.rrd            # desktop viewer
    python -m more.viz.view runs/evaluate/hard/more-10/*.rrd          # several files, one viewer
    python -m more.viz.view --web runs/demo/more/episode-000.rrd      # web viewer, http://127.0.0.1:9090
    python -m more.viz.view                                           # no files: wait for record=live

On a remote or headless machine use ``--web`` there and, on your own machine,
``ssh -N -L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876 <host>``, then open the URL it prints.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import subprocess
from collections.abc import Sequence
from pathlib import Path
from urllib.parse import quote

from more.viz.telemetry import rerun_cli_env, rerun_executable

log = logging.getLogger(__name__)

LOCALHOST = "127.0.0.1"
WEB_PORT = 9090
GRPC_PORT = 9876


def web_url(web_port: int = WEB_PORT, grpc_port: int = GRPC_PORT, host: str = LOCALHOST) -> str:
    """The page of a web viewer served by :func:`viewer_command` with ``web=True``: the viewer's
    HTTP port, told where its recording server is."""
    source = f"rerun+http://{host}:{grpc_port}/proxy"
    return f"http://{host}:{web_port}/?url={quote(source, safe='')}"


def live_url(grpc_port: int = GRPC_PORT, host: str = LOCALHOST) -> str:
    """Where ``record=live`` streams: the recording server of a viewer started without files (any
    rerun viewer listens on 9876 by default)."""
    return f"rerun+http://{host}:{grpc_port}/proxy"


def viewer_command(files: Sequence[str | Path], web: bool = False, web_port: int = WEB_PORT,
                   grpc_port: int = GRPC_PORT, bind: str = LOCALHOST) -> list[str]:
    """The ``rerun`` command line: the desktop viewer on ``files``; ``web``: the web viewer over HTTP
    (``web_port``) with its recording server (``grpc_port``). Both servers are bound to ``bind``; with
    no files the viewer waits for ``record=live`` streams on ``grpc_port``."""
    cmd = [str(rerun_executable()), *map(str, files), "--port", str(grpc_port), "--bind", bind]
    if web:
        cmd += ["--web-viewer", "--web-viewer-port", str(web_port)]
    return cmd


def start_viewer(cmd: Sequence[str], quiet: bool = True) -> subprocess.Popen:
    """Run a ``viewer_command`` in the background, analytics off, in a process group of its own:
    the ``rerun`` script runs the viewer binary as a child, which ``stop_viewer`` must reach too."""
    out = subprocess.DEVNULL if quiet else None
    return subprocess.Popen(list(cmd), env=rerun_cli_env(), stdout=out, stderr=out, start_new_session=True)


def stop_viewer(proc: subprocess.Popen, wait_s: float = 30.0) -> None:
    """Stop a ``start_viewer`` process and its children (SIGTERM, then SIGKILL after ``wait_s``)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait_s)
            return
        except subprocess.TimeoutExpired:
            continue


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m more.viz.view", description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="*", help=".rrd recordings (several open in one viewer)")
    ap.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1 instead")
    ap.add_argument("--web-port", type=int, default=WEB_PORT)
    ap.add_argument("--grpc-port", type=int, default=GRPC_PORT)
    args = ap.parse_args(argv)
    missing = [f for f in args.files if not Path(f).exists()]
    if missing:
        ap.error(f"no such recording: {', '.join(missing)} (run `make demo` or `make repro`, or pass record=... "
                 f"to a stage)")
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    cmd = viewer_command(args.files, web=args.web, web_port=args.web_port, grpc_port=args.grpc_port)
    if args.web:
        log.info("web viewer: %s\n  on a remote box: ssh -N -L %d:%s:%d -L %d:%s:%d <host>, then open the URL",
                 web_url(args.web_port, args.grpc_port), args.web_port, LOCALHOST, args.web_port,
                 args.grpc_port, LOCALHOST, args.grpc_port)
    if not args.files:
        log.info("waiting for record=live streams on %s", live_url(args.grpc_port))
    return subprocess.call(cmd, env=rerun_cli_env())


if __name__ == "__main__":
    raise SystemExit(main())
