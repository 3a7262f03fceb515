"""The README's result tables are the report's files, spliced in, never typed: a block

    <!-- include reports/out/table1.md -->
    ...
    <!-- end include -->

holds the named file's text. ``python -m reports.readme`` (``make readme``, after ``dvc repro``)
rewrites every block; ``--check`` only says which are stale (tests/test_readme.py runs it).
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from pathlib import Path

from more.infra.atomic import write_text

ROOT = Path(__file__).resolve().parents[1]
BLOCK = re.compile(r"(<!-- include (?P<path>\S+) -->\n)(?P<body>.*?)(<!-- end include -->)", re.S)


def splice(text: str, root: Path = ROOT) -> tuple[str, list[str]]:
    """``text`` with every include block holding its file (relative to ``root``), and the files whose
    block changed. A named file that does not exist is a ``FileNotFoundError`` naming it."""
    stale: list[str] = []

    def fill(m: re.Match[str]) -> str:
        path = root / m["path"]
        if not path.is_file():
            raise FileNotFoundError(f"{m['path']}: included by the README but absent (run `dvc repro`)")
        body = path.read_text()
        body = body if body.endswith("\n") else body + "\n"
        if body != m["body"]:
            stale.append(m["path"])
        return f"{m.group(1)}{body}{m.group(4)}"

    return BLOCK.sub(fill, text), stale


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m reports.readme", description=__doc__.split("\n\n")[0])
    ap.add_argument("file", nargs="?", type=Path, default=ROOT / "README.md")
    ap.add_argument("--check", action="store_true", help="only report stale blocks (exit 1 if any)")
    args = ap.parse_args(argv)
    text = args.file.read_text()
    new, stale = splice(text, ROOT)
    if args.check:
        for path in stale:
            print(f"{args.file.name}: the block of {path} is stale (run `make readme`)", file=sys.stderr)
        return 1 if stale else 0
    if new != text:
        write_text(args.file, new)
    print(f"{args.file.name}: {len(stale)} block(s) updated" + (f" ({', '.join(stale)})" if stale else ""))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
