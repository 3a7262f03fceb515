"""The README's result tables are the committed report's files (reports/readme.py), so a figure in the
README is always the one `dvc repro` wrote; the splicer itself rewrites stale blocks and names absent files."""

from __future__ import annotations

import pytest

from reports.readme import ROOT, main, splice


def test_readme_tables_are_the_report_files():
    text = (ROOT / "README.md").read_text()
    assert text.count("<!-- include reports/out/") >= 2
    assert main(["--check"]) == 0, "run `make readme` after `dvc repro`"


def test_splice_rewrites_stale_blocks_and_names_missing_files(tmp_path):
    (tmp_path / "t.md").write_text("| a |\n|---|\n| 1 |\n")
    doc = "x\n<!-- include t.md -->\n| old |\n<!-- end include -->\ny\n"
    new, stale = splice(doc, tmp_path)
    assert stale == ["t.md"] and new == "x\n<!-- include t.md -->\n| a |\n|---|\n| 1 |\n<!-- end include -->\ny\n"
    assert splice(new, tmp_path) == (new, [])
    with pytest.raises(FileNotFoundError, match="gone.md"):
        splice("<!-- include gone.md -->\n<!-- end include -->", tmp_path)
