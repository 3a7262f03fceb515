"""Generated benchmark suites: adversarial start states need a push; suites are cached as files."""

from __future__ import annotations

from more.world import AnalyticGrasp, cases
from more.world.suites import generate_filtered, generated_cases, suite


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
        # a folder of its own parent: a sibling holding more cases would be read instead (next tests)
        cfg = compose("evaluate", overrides=["cases=simple", f"cases.folder={tmp_path / 'apart' / 'one'}"])
    one = case_suite(cfg.cases, limit=1)
    assert (tmp_path / "apart" / "one" / "manifest.json").is_file(), "generated, not read from 'two'"
    assert len(one) == 1 and cases.dumps(one[0]) == cases.dumps(two[0])


def test_a_filtered_suite_is_the_same_generated_on_two_workers_as_on_one():
    serial = generate_filtered(3, 2, "adversarial", workers=1)
    shared = generate_filtered(3, 2, "adversarial", workers=2)
    assert [c.name for c in shared] == ["adv-000", "adv-001"]
    assert [cases.dumps(c) for c in shared] == [cases.dumps(c) for c in serial]


def test_a_smaller_suite_is_read_from_a_cached_larger_one_of_its_kind_and_seed(tmp_path):
    big = suite("adversarial", 2, 4, str(tmp_path / "a2"))
    small = suite("adversarial", 1, 4, str(tmp_path / "a1"))
    assert not (tmp_path / "a1").exists(), "read from a2, not generated again"
    assert cases.dumps(small[0]) == cases.dumps(big[0])
    other = suite("adversarial", 1, 5, str(tmp_path / "s5"))  # another seed: generated
    assert (tmp_path / "s5" / "manifest.json").is_file() and cases.dumps(other[0]) != cases.dumps(big[0])
    assert suite("simple", 1, 4, str(tmp_path / "simple"))[0].name == "simple-000"  # another kind: generated
