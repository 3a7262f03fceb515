"""A headless rerun server for the tests that stream a recording live (``record=live``)."""

from __future__ import annotations

import socket
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from more.viz.view import start_viewer, stop_viewer


def free_port() -> int:
    """A TCP port nothing on 127.0.0.1 listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def listening(port: int) -> bool:
    with socket.socket() as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


@contextmanager
def headless_server(executable: Path, received: Path) -> Iterator[int]:
    """The rerun ``executable`` serving on a free port of 127.0.0.1 and saving what it receives to
    ``received``; yields the port once it listens (up to 10 s), stops the server (and the viewer
    binary it started) on exit."""
    port = free_port()
    server = start_viewer([str(executable), "--port", str(port), "--bind", "127.0.0.1", "--save", str(received)])
    try:
        for _ in range(100):
            if listening(port):
                break
            time.sleep(0.1)
        yield port
    finally:
        stop_viewer(server)
