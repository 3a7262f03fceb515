"""``make setup``'s choice of torch build (``tools/torch_source.py``): the CPU build on a machine
without a GPU, from the public CPU index unless pip's own sources already serve it; TORCH_INDEX and
a GPU keep a CUDA build. The decision is tested without network; the probe of pip is run against
this machine's configured sources."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "tools" / "torch_source.py"
spec = importlib.util.spec_from_file_location("torch_source", SCRIPT)
torch_source = importlib.util.module_from_spec(spec)
spec.loader.exec_module(torch_source)


@pytest.mark.parametrize("index, cuda, resolved, expected", [
    ("", False, "2.13.0", ["--index-url", torch_source.CPU_INDEX]),  # the public index: its wheel is CUDA's
    ("", False, None, ["--index-url", torch_source.CPU_INDEX]),      # pip could not tell
    ("", False, "2.13.0+cpu", []),                                   # a mirror that serves the CPU wheel
    ("", True, "2.13.0", []),                                        # a GPU: the default (CUDA) wheel
    ("https://download.pytorch.org/whl/cu128", False, "2.13.0+cpu",
     ["--index-url", "https://download.pytorch.org/whl/cu128"]),     # the README's one variable wins
])
def test_the_choice_of_index(index, cuda, resolved, expected):
    assert torch_source.choose(index, cuda, resolved) == expected


def test_the_command_on_a_machine_with_the_public_index_names_the_cpu_build():
    env = {k: v for k, v in os.environ.items() if k != "TORCH_INDEX"}
    out = subprocess.run([sys.executable, str(SCRIPT), "2.13.0", "--resolved", "2.13.0", "--no-cuda"],
                         capture_output=True, text=True, env=env, check=True).stdout.split()
    assert out == ["--index-url", "https://download.pytorch.org/whl/cpu"]
    make = subprocess.run(["make", "-n", "-B", "-f", "Makefile", ".venv/.installed-core"], cwd=ROOT,
                          capture_output=True, text=True, check=True).stdout
    assert "torch==2.13.0 $(.venv/bin/python tools/torch_source.py 2.13.0)" in make, "make asks the script"


def test_this_machine_resolves_a_cpu_build():
    """What pip's configured sources here give, and what the project's environment holds."""
    resolved = torch_source.resolved_version(sys.executable, torch.__version__.split("+")[0])
    args = torch_source.choose("", torch_source.has_cuda(), resolved)
    assert args == [] if (resolved or "").endswith("+cpu") else args == ["--index-url", torch_source.CPU_INDEX]
    if not torch_source.has_cuda():
        assert torch.version.cuda is None and torch.__version__.endswith("+cpu"), torch.__version__
