"""The README's result tables are the committed report's files (reports/readme.py), so a figure in the
README is always the one `dvc repro` wrote; the splicer itself rewrites stale blocks and names absent files."""

from __future__ import annotations

import pytest
import yaml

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


def stale_stages(current: dict, ran: dict) -> list[str]:
    """Stages of lock ``ran`` whose deps differ from the same stage's in lock ``current`` (both
    ``dvc.lock`` dicts), leaving out the deps another profile changes on purpose: the outputs of
    stages run there with other parameters (the claim's 5-trial evaluations) and what reads them."""
    now, then = current["stages"], ran["stages"]
    changed: set[str] = set()  # output paths (with a trailing /) the other profile changed on purpose

    def touches(path: str) -> bool:
        p = path.rstrip("/") + "/"
        return any(p.startswith(c) or c.startswith(p) for c in changed)

    grew = True
    while grew:  # the stages run there with other parameters, then everything downstream of them
        before = len(changed)
        for n in then.keys() & now.keys():
            other_params = then[n].get("params") != now[n].get("params")
            if other_params or any(touches(d["path"]) for d in then[n].get("deps", [])):
                changed |= {o["path"].rstrip("/") + "/" for o in then[n].get("outs", [])}
        grew = len(changed) > before

    def deps(stage: dict) -> list[tuple[str, str]]:
        return sorted((d["path"], d.get("md5", "")) for d in stage.get("deps", []) if not touches(d["path"]))

    return sorted(n for n in then.keys() & now.keys() if deps(then[n]) != deps(now[n]))


@pytest.mark.parametrize("profile", ["claim", "full"])
def test_a_committed_profile_report_ran_the_current_pipeline(profile):
    """reports/<profile>/ (`make <profile>`) is committed, so it must be of today's code and networks:
    every stage it ran has the deps (code, configs, data, weights) the workspace's dvc.lock has."""
    folder = ROOT / "reports" / profile
    if not folder.exists():
        pytest.skip(f"no reports/{profile}/ committed")
    assert (folder / "pipeline.lock").exists(), f"reports/{profile}/ without the pipeline.lock `make {profile}` writes"
    ran = yaml.safe_load((folder / "pipeline.lock").read_text())
    stale = stale_stages(yaml.safe_load((ROOT / "dvc.lock").read_text()), ran)
    assert not stale, f"reports/{profile}/ is stale (stages {stale} changed since): run `make {profile}`"
    assert {"report", "evaluate_more@hard-10", "evaluate_mcts@hard-50"} <= ran["stages"].keys()


def test_the_profile_report_check_sees_changed_code_or_weights_but_not_its_own_runs():
    current = yaml.safe_load((ROOT / "dvc.lock").read_text())
    ran = yaml.safe_load((ROOT / "dvc.lock").read_text())
    assert stale_stages(current, ran) == []
    ran["stages"]["evaluate_more@hard-10"]["params"]["params.yaml"]["evaluate.trials"] = 5  # rerun there ...
    for o in ran["stages"]["evaluate_more@hard-10"]["outs"]:
        o["md5"] = "1" * 32
    for d in ran["stages"]["report"]["deps"]:  # ... so what reads its outputs differs, on purpose
        if d["path"].startswith("runs/evaluate"):
            d["md5"] = "2" * 32 + ".dir"
    assert stale_stages(current, ran) == []
    code = next(d for d in ran["stages"]["train_ppn_stage2"]["deps"] if d["path"].startswith("more"))
    code["md5"] = "0" * 32
    assert stale_stages(current, ran) == ["train_ppn_stage2"]
