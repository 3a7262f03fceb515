"""The provenance of a full reproduction (``make repro``): each stage's wall time, read from that run's
own log, next to the machine's speed measured in the same run.

    dvc repro 2>&1 | python -m reports.repro clock runs/repro/dvc.log     # echoes, and stamps each line
    python -m reports.repro report runs/repro reports/repro               # -> reports/repro/REPORT.md, times.md

``clock`` writes every line of its input with the epoch second it arrived at; ``report`` reads that
log (a stage runs from its ``Running stage '<name>'`` line to the next stage's, the last one to the
log's end), ``start`` (the epoch second ``make repro`` began, set-up included) and the benchmark's
lines measured before and after the stages (``speed-before.txt``, ``speed-after.txt``: ``name: value
unit``), and writes the report. ``times.md`` is its summary table, which the README splices in.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from more.infra.atomic import write_text

RUNNING = re.compile(r"Running stage '(?P<name>[^']+)'")
SKIPPED = re.compile(r"Stage '(?P<name>[^']+)' didn't change, skipping")
SPEED = re.compile(r"^(?P<name>\w+): (?P<value>[0-9.]+) ?(?P<unit>\S*)$")
REFERENCE_PUSH_MS = 32.0
"""The reference speed the budgets are judged at (docs/DESIGN.md §7): ``push_ms`` at most this."""
BUDGET_MIN = 30.0
"""``make repro``'s budget at reference speed, minutes."""


def clock(lines: Iterable[str], log: Path, now: Callable[[], float] = time.time) -> None:
    """Echo ``lines`` and append each to ``log`` as ``<epoch seconds> <line>``."""
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as sink:
        for line in lines:
            sys.stdout.write(line)
            sys.stdout.flush()
            sink.write(f"{now():.0f} {line.rstrip(chr(10))}\n")
            sink.flush()


@dataclass(frozen=True)
class StageTime:
    """One stage of the run: its name, wall seconds (0 when DVC skipped it) and whether it ran."""

    name: str
    seconds: float
    ran: bool


def stage_times(log_lines: Sequence[str]) -> tuple[list[StageTime], float, float]:
    """The stages of a clocked DVC log, and its first and last epoch seconds."""
    stamped = [(float(t), text) for t, _, text in (line.partition(" ") for line in log_lines if line.strip())]
    if not stamped:
        raise ValueError("the DVC log is empty: did `dvc repro` run?")
    starts = [(t, m["name"]) for t, text in stamped if (m := RUNNING.search(text))]
    skipped = [m["name"] for _, text in stamped if (m := SKIPPED.search(text))]
    end = stamped[-1][0]
    out = [StageTime(name, (starts[i + 1][0] if i + 1 < len(starts) else end) - t, True)
           for i, (t, name) in enumerate(starts)]
    out += [StageTime(name, 0.0, False) for name in skipped]
    return out, stamped[0][0], end


def speed(path: Path) -> dict[str, tuple[float, str]]:
    """The benchmark's ``name: value unit`` lines of ``path``."""
    found = {}
    for line in path.read_text().splitlines():
        if m := SPEED.match(line.strip()):
            found[m["name"]] = (float(m["value"]), m["unit"])
    return found


def _commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                              check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "?"


def summary(stages: Sequence[StageTime], total_s: float, setup_s: float, before: dict, after: dict) -> str:
    """The short table the README quotes: the run's wall time and the machine's speed."""
    push = [v[0] for v in (before.get("push_ms"), after.get("push_ms")) if v]
    ppn = [v[0] for v in (before.get("ppn_state_ms"), after.get("ppn_state_ms")) if v]
    ran = sum(s.ran for s in stages)
    at_ref = push and max(push) <= REFERENCE_PUSH_MS
    met = "yes" if total_s / 60 <= BUDGET_MIN else "**no**"
    verdict = met if at_ref else ("not judged (the machine ran slower than reference speed)" if push
                                  else "not judged (no speed measured)")
    rows = [("`make repro`, set-up included", f"{total_s / 60:.1f} min"),
            ("of it: set-up", f"{setup_s / 60:.1f} min"),
            ("stages run (of them skipped)", f"{ran} ({len(stages) - ran})"),
            ("push_ms before / after the stages", " / ".join(f"{v:.1f} ms" for v in push) or "-"),
            ("ppn_state_ms before / after", " / ".join(f"{v:.1f} ms" for v in ppn) or "-"),
            (f"within {BUDGET_MIN:.0f} min at reference speed (push_ms <= {REFERENCE_PUSH_MS:.0f} ms)", verdict)]
    return "| | |\n|---|---|\n" + "".join(f"| {a} | {b} |\n" for a, b in rows)


def report(runs: Path, out: Path) -> str:
    """Write ``out/REPORT.md`` (every stage's time) and ``out/times.md`` (the summary) from ``runs``."""
    text = (runs / "dvc.log").read_bytes().decode(errors="replace")  # bytes: progress bars hold bare \r
    stages, first, last = stage_times(text.split("\n"))
    start = float((runs / "start").read_text().split()[0]) if (runs / "start").is_file() else first
    before, after = (speed(runs / f"speed-{k}.txt") if (runs / f"speed-{k}.txt").is_file() else {}
                     for k in ("before", "after"))
    table = summary(stages, last - start, first - start, before, after)
    lines = [f"# Reproduction time (commit {_commit()})", "",
             "Regenerated by `make repro` (set-up, `python -m more.bench --only push_ms --only ppn_state_ms`, "
             "`dvc repro`, the benchmark again, then `python -m reports.repro report`); each stage's time is "
             "read from that run's clocked DVC log.", "", table, "## Stages", "", "| stage | wall time | |",
             "|---|---|---|"]
    lines += [f"| {s.name} | {s.seconds:.0f} s | {'ran' if s.ran else 'unchanged, skipped'} |" for s in stages]
    out.mkdir(parents=True, exist_ok=True)
    write_text(out / "times.md", table)
    write_text(out / "REPORT.md", "\n".join(lines) + "\n")
    return table


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.repro", description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="command", required=True)
    c = sub.add_parser("clock", help="echo stdin and append it, each line stamped, to LOG")
    c.add_argument("log", type=Path)
    r = sub.add_parser("report", help="write OUT/REPORT.md and OUT/times.md from RUNS (dvc.log, start, speed-*.txt)")
    r.add_argument("runs", type=Path)
    r.add_argument("out", type=Path)
    args = ap.parse_args(argv)
    if args.command == "clock":
        clock(sys.stdin, args.log)
    else:
        print(report(args.runs, args.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
