"""Generated benchmark suites: adversarial start states need a push; suites are cached as files."""

from __future__ import annotations

from more.world import AnalyticGrasp, cases
from more.world.suites import generated_cases


def test_generated_suite_is_written_reused_and_regenerated_on_change(tmp_path, world):
    folder = tmp_path / "suite"
    first = generated_cases(5, 1, 2, str(folder))
    names = sorted(p.name for p in folder.glob("*.txt"))
    assert names == ["adv-000.txt", "easy-000.txt", "easy-001.txt"]
    assert [c.name for c in first] == ["adv-000", "easy-000", "easy-001"]
    stamp = {p.name: p.stat().st_mtime_ns for p in folder.glob("*.txt")}
    again = generated_cases(5, 1, 2, str(folder))
    assert [cases.dumps(c) for c in again] == [cases.dumps(c) for c in first]
    assert {p.name: p.stat().st_mtime_ns for p in folder.glob("*.txt")} == stamp, "read back, not rewritten"
    other = generated_cases(6, 0, 2, str(folder))
    assert sorted(p.name for p in folder.glob("*.txt")) == ["easy-000.txt", "easy-001.txt"]
    assert cases.dumps(other[0]) != cases.dumps(first[1])
    # the adversarial case's start state needs a push; the easy ones have 3-6 blocks
    world.load(first[0])
    assert AnalyticGrasp().evaluate(world.observe()).score <= 0.8
    assert 5 <= len(first[0].objects) <= 11 and all(3 <= len(c.objects) <= 6 for c in first[1:])


def test_simple_suite_is_a_small_tight_packing_whose_target_needs_a_push(tmp_path, world):
    from hydra import compose, initialize_config_dir  # noqa: PLC0415

    from more.world.suites import suite  # noqa: PLC0415
    from pipelines.compose import case_suite  # noqa: PLC0415

    two = suite("simple", 2, 0, str(tmp_path / "two"))
    assert [c.name for c in two] == ["simple-000", "simple-001"]
    assert all(4 <= len(c.objects) <= 6 for c in two)
    for case in two:
        world.load(case)
        assert AnalyticGrasp().evaluate(world.observe()).score <= 0.8
    # case i does not depend on the suite's size: `limit` generates a prefix only
    conf = str(__import__("pathlib").Path(__file__).resolve().parents[1] / "conf")
    with initialize_config_dir(config_dir=conf, version_base="1.3"):
        cfg = compose("evaluate", overrides=["cases=simple", f"cases.folder={tmp_path / 'one'}"])
    one = case_suite(cfg.cases, limit=1)
    assert len(one) == 1 and cases.dumps(one[0]) == cases.dumps(two[0])
