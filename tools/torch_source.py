"""Which package index ``make setup`` installs torch from: prints pip's arguments for it (empty: pip's
configured sources as they are).

    python3 tools/torch_source.py 2.13.0            # what make runs (stdlib only: before the venv has anything)
    python3 tools/torch_source.py 2.13.0 --resolved 2.13.0 --no-cuda   # the decision alone, no pip, no network

The default Linux wheel of torch on the public index is the CUDA build (several GB of CUDA
libraries), which a machine without an NVIDIA GPU cannot use. So:

1. ``TORCH_INDEX`` set: that index (a CUDA build: ``https://download.pytorch.org/whl/cu128``).
2. An NVIDIA GPU (``nvidia-smi -L`` lists one): pip's configured sources, which give the CUDA build.
3. Otherwise pip is asked which build its configured sources would install (``pip install --dry-run``,
   metadata only); a CPU build (``+cpu``) is taken from there, as on a machine whose mirror serves the
   CPU wheel; anything else means the public index, and the CPU index replaces it.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

CPU_INDEX = "https://download.pytorch.org/whl/cpu"


def has_cuda() -> bool:
    """An NVIDIA driver that lists at least one GPU."""
    smi = shutil.which("nvidia-smi")
    if smi is None:
        return False
    try:
        out = subprocess.run([smi, "-L"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return out.returncode == 0 and "GPU" in out.stdout


def resolved_version(python: str, version: str) -> str | None:
    """The torch version pip's configured sources would install for ``torch==version`` (None when pip
    cannot tell, e.g. offline)."""
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "report.json"
        cmd = [python, "-m", "pip", "install", "--dry-run", "--no-deps", "--quiet", "--ignore-installed",
               "--report", str(report), f"torch=={version}"]
        try:
            subprocess.run(cmd, capture_output=True, timeout=600, check=True)
            items = json.loads(report.read_text())["install"]
        except (OSError, subprocess.SubprocessError, ValueError, KeyError):
            return None
    return next((i["metadata"]["version"] for i in items if i["metadata"]["name"] == "torch"), None)


def choose(index: str, cuda: bool, resolved: str | None) -> list[str]:
    """pip's arguments for torch: ``--index-url <index>`` or nothing (the configured sources)."""
    if index:
        return ["--index-url", index]
    if cuda:
        return []
    if resolved is not None and resolved.endswith("+cpu"):
        return []
    return ["--index-url", CPU_INDEX]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("version", help="the torch version (Makefile's TORCH_VERSION)")
    parser.add_argument("--python", default=sys.executable, help="the interpreter whose pip is asked")
    parser.add_argument("--resolved", help="the version pip would install, instead of asking pip")
    parser.add_argument("--no-cuda", action="store_true", help="decide as on a machine without a GPU")
    args = parser.parse_args(argv)
    index = os.environ.get("TORCH_INDEX", "")
    cuda = False if args.no_cuda else has_cuda()
    needs_pip = not index and not cuda and args.resolved is None
    resolved = resolved_version(args.python, args.version) if needs_pip else args.resolved
    print(" ".join(choose(index, cuda, resolved)))


if __name__ == "__main__":
    main()
