"""No usage data from rerun, ever: the switch and the CLI helpers every recorder and viewer command uses.

rerun's usage analytics (PostHog events, sent to ``tel.rerun.io``) are collected by the
``rerun`` executable (viewer and CLI: every command, ``rrd verify`` included, records a
``cli_command_invoked`` event and writes ``~/.config/rerun/analytics.json`` plus a session file under
``~/.local/share/rerun/analytics/``). Rerun 0.41 has no ``RERUN_ANALYTICS`` variable: its pipeline
(``re_analytics``) is off when the config says ``analytics_enabled: false`` (``rerun analytics disable``,
a per-user file outside the project) or when the environment variable ``CI`` is set to any value,
unless ``FORCE_RERUN_ANALYTICS`` is truthy. The Python SDK writing to a file sends nothing (checked: no
config or session file appears). :func:`disable_rerun_analytics` therefore sets ``CI=1`` (setdefault),
removes ``FORCE_RERUN_ANALYTICS``, and sets ``TELEMETRY_ENABLED=false`` (rerun's own performance-tracing
switch; off the OTLP export path too) in ``os.environ``, so that every ``rerun`` process started from
here inherits it. The recorder calls it before importing rerun; use :func:`rerun_cli_env` for the
environment of a ``subprocess`` running the CLI.
"""

from __future__ import annotations

import os
import shutil
import sys
from collections.abc import MutableMapping
from pathlib import Path
from typing import Any

_NO_TELEMETRY_ENV = {
    "CI": "1",  # re_analytics: any value of CI turns the analytics pipeline off
    "TELEMETRY_ENABLED": "false",  # re_perf_telemetry: no tracing subscribers / OTLP export
}


def disable_rerun_analytics(env: MutableMapping[str, str] | None = None) -> MutableMapping[str, str]:
    """Make rerun (SDK and every ``rerun`` executable started with ``env``) send no usage data.

    Sets ``CI=1`` and ``TELEMETRY_ENABLED=false`` unless already set and drops
    ``FORCE_RERUN_ANALYTICS`` (which would override ``CI``). ``env`` defaults to ``os.environ``
    (so child processes inherit it); returns ``env``. See the module docstring for the evidence.
    """
    env = os.environ if env is None else env
    for key, value in _NO_TELEMETRY_ENV.items():
        env.setdefault(key, value)
    env.pop("FORCE_RERUN_ANALYTICS", None)
    return env


def rerun_cli_env() -> dict[str, str]:
    """A copy of ``os.environ`` with rerun's analytics off, for ``subprocess.run(..., env=...)``."""
    return dict(disable_rerun_analytics(dict(os.environ)))


def rerun_executable() -> Path:
    """The ``rerun`` CLI of this interpreter's environment (next to ``sys.executable``), else PATH's."""
    here = Path(sys.executable).parent / ("rerun.exe" if os.name == "nt" else "rerun")
    if here.exists():
        return here
    found = shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("no rerun executable next to sys.executable nor on PATH")
    return Path(found)


def import_rerun() -> Any:
    disable_rerun_analytics()
    import rerun

    return rerun
