"""The report rebuilt from hand-made evaluation runs: every number recomputed from episodes.csv,
the paper's rows beside ours, the targets judged from the same numbers, the ablation table, and the
report folder with its figures (no stage output needed)."""

from __future__ import annotations

import json
import math
from dataclasses import replace
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from more.evaluation.metrics import counted_actions, identical_trials, per_case, unsolved_cases
from more.evaluation.results import (
    Paired,
    ablation_table,
    best_grasp,
    find_runs,
    grasp_table,
    paired_difference,
    pick,
)
from reports import paper
from reports.build import build
from reports.tables import lifelong_markdown, lifelong_table, markdown, must_reach, results_table, table_runs

ROOT = Path(__file__).resolve().parents[1]


def _episodes(planner: str, budget: int, rows: list[tuple]) -> pd.DataFrame:
    """rows: (case, completed, actions, grasp attempts, seconds[, executed actions]); one success per
    completed trial. With the sixth item the frame has episodes.csv's ``reason`` and ``actions`` columns."""
    out = []
    for k, (case, done, actions, attempts, secs, *trace) in enumerate(rows):
        row = dict(case=case, trial=k, seed=k, planner=planner, budget=budget, completed=done,
                   num_actions=actions, num_pushes=actions - attempts, grasp_attempts=attempts,
                   grasp_successes=done, plan_s=secs * 0.9, exec_s=secs * 0.1, total_s=secs)
        if trace:
            row.update(reason="grasped" if done else "action_cap", decisions=actions - attempts, simulations=0,
                       actions=trace[0])
        out.append(row)
    return pd.DataFrame(out)


def _write(root: Path, planner: str, budget: int, rows) -> None:
    folder = root / f"{planner}-{budget}"
    folder.mkdir(parents=True)
    _episodes(planner, budget, rows).to_csv(folder / "episodes.csv", index=False)


@pytest.fixture
def hard(tmp_path) -> Path:
    suite = tmp_path / "evaluate" / "hard"
    # MCTS-50: A 3 actions in 10 s and 5 in 20 s; B 2 in 6 s twice
    _write(suite, "mcts", 50, [("A", 1, 3, 1, 10.0), ("A", 1, 5, 2, 20.0), ("B", 1, 2, 1, 6.0), ("B", 1, 2, 1, 6.0)])
    # MCTS-10: A fails once (15 actions, no grasp)
    _write(suite, "mcts", 10, [("A", 0, 15, 0, 9.0), ("A", 1, 3, 1, 5.0), ("B", 1, 2, 1, 3.0), ("B", 1, 2, 1, 3.0)])
    # MORE-10: 3 + 3 on A (2.0 s), 2 + 2 on B (1.0 s) -> exactly MCTS-50's B, one action fewer on A
    _write(suite, "more", 10, [("A", 1, 3, 1, 2.0), ("A", 1, 3, 1, 2.0), ("B", 1, 2, 1, 1.0), ("B", 1, 2, 1, 1.0)])
    # MORE-50: A 5 actions (two grasps, one failed) in 6 s, B 2 in 4 s
    _write(suite, "more", 50, [("A", 1, 5, 2, 6.0), ("A", 1, 5, 2, 6.0), ("B", 1, 2, 1, 4.0), ("B", 1, 2, 1, 4.0)])
    _write(suite, "ppn", 0, [("A", 1, 6, 1, 0.5), ("A", 0, 15, 0, 1.5), ("B", 1, 2, 1, 0.2), ("B", 1, 2, 1, 0.2)])
    return suite


def test_table_recomputes_every_number_from_episodes(hard):
    runs = table_runs(hard, 50)
    assert [r.label for r in runs] == ["MORE-50", "MCTS-50", "PPN"]
    table = results_table(runs, paper.TABLE_I).set_index("method")
    ours = table[table["source"] == "ours"]
    # MCTS-50: actions (8/2 + 4/2)/2 = 3; time (15 + 6)/2; grasp success (2/3 + 1)/2
    assert ours.loc["MCTS-50", "actions"] == pytest.approx(3.0)
    assert ours.loc["MCTS-50", "time_s"] == pytest.approx(10.5)
    assert ours.loc["MCTS-50", "grasp_success"] == pytest.approx((2 / 3 + 1) / 2)
    # PPN: A 21 actions / 1 success = 21, B 2 -> 11.5; completion (0.5 + 1) / 2
    assert ours.loc["PPN", "actions"] == pytest.approx(11.5) and ours.loc["PPN", "completion"] == 0.75
    assert ours.loc["MORE-50", "grasp_success"] == pytest.approx(0.75)
    assert table.loc["MORE-50"].iloc[1]["source"] == "paper" and table.loc["MCTS-50"].iloc[1]["time_s"] == 208.0
    # every case counted: PPN's A (6 + 15 + cap 15) / 2 = 18, B 2 -> 10.0; one case with an unsolved trial
    assert ours.loc["PPN", "counted"] == pytest.approx(10.0) and ours.loc["PPN", "unsolved"] == 1
    assert ours.loc["MCTS-50", "counted"] == pytest.approx(3.0) and ours.loc["MCTS-50", "identical"] == 0
    text = markdown(results_table(runs, paper.TABLE_I))
    assert "| method | actions | counted actions (unsolved trial +15) | completion | unsolved cases | time |" in text
    assert "| ours | MCTS-50 | 3.00 | 3.00 | 100.0% | 0 | 10.50 s | 83.3% | 2 x 2 |" in text
    assert "| ours | PPN | 11.50 | 10.00 | 75.0% | 1 | 0.60 s | 100.0% | 2 x 2 |" in text
    assert "| paper | MORE-50 | 2.61 | - | 100.0% | - | 82.00 s | 99.2% | - |" in text


def test_table_falls_back_to_the_largest_budget(hard):
    assert [r.label for r in table_runs(hard, 20)] == ["MORE-50", "MCTS-50", "PPN"]
    assert pick(find_runs(hard), "mcts").budget == 50 and pick(find_runs(hard), "mcts", 7) is None


def test_targets_are_judged_from_the_same_numbers(hard):
    p = paired_difference(pick(find_runs(hard), "more", 10), pick(find_runs(hard), "mcts", 50))
    assert (p.mean, p.n, p.se) == (pytest.approx(-0.5), 2, pytest.approx(0.5))  # A: 3 - 4, B: 2 - 2
    assert tuple(p) == (p.mean, p.se, p.n) and (p.completion_a, p.completion_b, p.cap) == (1.0, 1.0, 15)
    checks = {claim: (met, numbers) for claim, met, numbers in must_reach(hard)}
    met, numbers = checks[MORE10_CLAIM]
    assert met is True and numbers == (
        "MORE-10 2.50 actions, 100.0% completion, unsolved: none vs MCTS-50 3.00 actions, 100.0% completion, "
        "unsolved: none; paired difference -0.50 +- 0.50 (SE) over 2 cases, an unsolved trial counted as its "
        "actions + 15")
    met, numbers = checks["MORE-10 time <= 0.3 x MCTS-50"]
    assert met is True and numbers == "1.50 s vs 10.50 s = 0.14 x"
    met, numbers = checks["MORE-50 time <= 0.5 x MCTS-50"]
    assert met is True and numbers == "5.00 s vs 10.50 s = 0.48 x"
    met, numbers = checks[MORE50_CLAIM]  # A 5 - 4, B 2 - 2
    assert met is False and numbers.endswith("paired difference +0.50 +- 0.50 (SE) over 2 cases, an unsolved "
                                             "trial counted as its actions + 15")
    for label in ("MORE-10", "MORE-50"):
        assert checks[f"{label} completes every case (100 %)"] == (
            True, "100.0% completion over 2 cases x 2; unsolved: none")
    assert checks["PPN fastest"][0] is True
    met, numbers = checks["PPN alone: <= 4.0 actions per case and >= 95 % completion (paper: 3.68 / 100%)"]
    assert met is False and numbers == "11.50 actions, 75.0% completion; unsolved: A"


MORE10_CLAIM = ("MORE-10 needs no more actions than MCTS-50 (within 2 paired standard errors; every case counted, "
                "at least MCTS-50's completion)")
MORE50_CLAIM = "MORE-50 no more actions than MCTS-50 (every case counted, at least MCTS-50's completion)"


def _suite(root: Path, runs: dict[tuple[str, int], list[tuple]]) -> Path:
    for (planner, budget), rows in runs.items():
        _write(root, planner, budget, rows)
    return root


def test_counted_actions_charge_the_cap_to_every_unsolved_trial():
    eps = _episodes("more", 10, [("A", 1, 3, 1, 1.0), ("A", 0, 3, 0, 1.0), ("B", 0, 3, 0, 1.0), ("C", 1, 2, 1, 1.0)])
    # A: (3 + (3 + 15)) / 2; B: unsolved at 3 actions with cap 15 counts 18; C solved: its 2
    assert counted_actions(eps).to_dict() == {"A": 10.5, "B": 18.0, "C": 2.0}
    assert counted_actions(eps, cap=10).to_dict() == {"A": 8.0, "B": 13.0, "C": 2.0}
    assert unsolved_cases(eps) == ["A", "B"]
    assert per_case(eps)["actions"].isna().tolist() == [False, True, False]  # the reference's figure drops B


def test_a_planted_unsolved_case_turns_no_more_actions_from_yes_to_no(tmp_path):
    mcts = [("A", 1, 4, 1, 8.0), ("B", 1, 3, 1, 8.0), ("C", 1, 3, 1, 8.0)]
    solved = _suite(tmp_path / "solved", {("mcts", 50): mcts, ("more", 50): [
        ("A", 1, 3, 1, 1.0), ("B", 1, 3, 1, 1.0), ("C", 1, 3, 1, 1.0)]})
    # the same actions everywhere, but C left unsolved after its 3 actions
    planted = _suite(tmp_path / "planted", {("mcts", 50): mcts, ("more", 50): [
        ("A", 1, 3, 1, 1.0), ("B", 1, 3, 1, 1.0), ("C", 0, 3, 0, 1.0)]})
    yes = paired_difference(pick(find_runs(solved), "more", 50), pick(find_runs(solved), "mcts", 50))
    no = paired_difference(pick(find_runs(planted), "more", 50), pick(find_runs(planted), "mcts", 50))
    assert yes.no_more_actions() and yes.mean == pytest.approx(-1 / 3) and yes.n == 3
    # C counts 3 + 15 = 18 against MCTS-50's 3: (-1 + 0 + 15) / 3 over all 3 cases (not -0.5 over 2)
    assert no.n == 3 and no.mean == pytest.approx(14 / 3) and no.actions_a == pytest.approx((3 + 3 + 18) / 3)
    assert not no.no_more_actions() and not no.no_more_actions(se_factor=2.0)
    assert no.unsolved_a == ("C",) and no.unsolved_b == () and no.completion_a == pytest.approx(2 / 3)
    before = {c: m for c, m, _ in must_reach(solved)}
    after = {c: (m, numbers) for c, m, numbers in must_reach(planted)}
    assert before[MORE50_CLAIM] is True and after[MORE50_CLAIM][0] is False
    assert "MORE-50 8.00 actions, 66.7% completion, unsolved: C vs MCTS-50 3.33 actions" in after[MORE50_CLAIM][1]
    assert before["MORE-50 completes every case (100 %)"] is True
    assert after["MORE-50 completes every case (100 %)"] == (False, "66.7% completion over 3 cases x 1; unsolved: C")
    assert after["MORE-50 time <= 0.5 x MCTS-50"][0] is True  # the time rows: the same runs, unchanged


def test_a_planner_with_lower_completion_never_passes(tmp_path):
    # cap 2: MORE-10's failed A counts 1 + 2 = 3 against MCTS-50's solved 9, far fewer, yet it failed a case
    suite = _suite(tmp_path, {("mcts", 50): [("A", 1, 9, 1, 8.0), ("B", 1, 2, 1, 8.0)],
                              ("more", 10): [("A", 0, 1, 0, 1.0), ("B", 1, 2, 1, 1.0)]})
    p = paired_difference(pick(find_runs(suite), "more", 10), pick(find_runs(suite), "mcts", 50), cap=2)
    assert p.mean == pytest.approx(-3.0) and p.cap == 2 and p.completion_a == 0.5 and p.completion_b == 1.0
    assert not p.no_more_actions(2.0) and not p.no_more_actions(100.0)
    assert {c: m for c, m, _ in must_reach(suite, cap=2)}[MORE10_CLAIM] is False
    for mean, se in [(-5.0, 0.1), (0.0, 0.0), (1.0, 10.0), (-1.0, math.nan)]:
        lower = Paired("a", "b", mean, se, 3, 2.0, 3.0, 0.9, 1.0, ("x",), (), 15)
        assert not lower.no_more_actions(2.0) and not lower.no_more_actions(0.0)
        assert replace(lower, completion_a=1.0).no_more_actions(2.0) == (mean <= 2.0 * (0.0 if math.isnan(se) else se))


def test_identical_trials_are_detected_and_reported(tmp_path):
    suite = _suite(tmp_path, {
        ("mcts", 50): [("A", 1, 2, 1, 8.0, "p 1 2 3 4;g 5 6 0"), ("A", 1, 2, 1, 8.0, "p 9 9 9 9;g 5 6 0"),
                       ("B", 1, 1, 1, 8.0, "g 1 1 0"), ("B", 1, 1, 1, 8.0, "g 1 1 0")],
        ("more", 10): [("A", 1, 2, 1, 1.0, "p 1 2 3 4;g 5 6 0"), ("A", 1, 2, 1, 1.0, "p 1 2 3 4;g 5 6 0"),
                       ("B", 1, 1, 1, 1.0, "g 1 1 0"), ("B", 1, 1, 1, 1.0, "g 1 1 0")]})
    more10, mcts50 = pick(find_runs(suite), "more", 10), pick(find_runs(suite), "mcts", 50)
    assert identical_trials(more10.episodes()) == 2 and identical_trials(mcts50.episodes()) == 0  # A's pushes differ
    same_trace = more10.episodes().assign(completed=[1, 0, 1, 1])  # the same actions, another outcome
    assert identical_trials(same_trace) == 0
    assert identical_trials(more10.episodes().iloc[[0, 2]]) == 0  # one trial per case: nothing repeated
    assert identical_trials(more10.episodes().drop(columns="actions")) == 0  # nothing to tell trials apart by
    text = markdown(results_table([more10, mcts50], {}))
    assert "| ours | MORE-10 | 1.50 | 1.50 | 100.0% | 0 | 1.00 s | 100.0% | 2 x 2 identical trials |" in text
    assert "| ours | MCTS-50 | 1.50 | 1.50 | 100.0% | 0 | 8.00 s | 100.0% | 2 x 2 |" in text
    numbers = {c: n for c, _, n in must_reach(suite)}[MORE10_CLAIM]
    assert numbers.startswith("MORE-10 1.50 actions, 100.0% completion, unsolved: none, 2 identical trials vs "
                              "MCTS-50 1.50 actions, 100.0% completion, unsolved: none; ")


def test_runs_of_other_cases_or_caps_are_not_compared(tmp_path):
    suite = _suite(tmp_path, {("mcts", 50): [("A", 1, 2, 1, 8.0), ("B", 1, 2, 1, 8.0)],
                              ("more", 10): [("A", 1, 2, 1, 1.0), ("C", 1, 2, 1, 1.0)]})
    more10, mcts50 = pick(find_runs(suite), "more", 10), pick(find_runs(suite), "mcts", 50)
    with pytest.raises(ValueError, match=r"MORE-10 \(.*more-10\) and MCTS-50 \(.*mcts-50\) played other cases: "
                                         r"only MORE-10: \['C'\], only MCTS-50: \['B'\]"):
        paired_difference(more10, mcts50)
    with pytest.raises(ValueError, match="played other cases"):
        must_reach(suite)
    # the cap each run played under comes from its resume log's settings
    _write(tmp_path / "capped", "more", 10, [("A", 0, 10, 0, 1.0)])
    _write(tmp_path / "capped", "mcts", 50, [("A", 0, 15, 0, 1.0)])
    header = {"stamp": "x", "settings": {"config": {"episode": {"max_actions": 10}}}}
    (tmp_path / "capped" / "more-10" / "episodes.jsonl").write_text(json.dumps(header) + "\n")
    capped, plain = pick(find_runs(tmp_path / "capped"), "more", 10), pick(find_runs(tmp_path / "capped"), "mcts", 50)
    assert capped.action_cap() == 10 and plain.action_cap() == 15
    with pytest.raises(ValueError, match="action cap of 10"):
        paired_difference(capped, plain)
    assert paired_difference(capped, plain, cap=15).mean == pytest.approx((10 + 15) - (15 + 15))


def test_ablation_table_joins_main_runs_fractions_and_depths(hard, tmp_path):
    ablate = tmp_path / "ablate"
    _write(ablate / "data-0.5", "more", 10, [("A", 1, 5, 1, 3.0), ("B", 1, 3, 1, 2.0)])
    (ablate / "data-0.5" / "stage2").mkdir()
    (ablate / "data-0.5" / "stage2" / "metrics.json").write_text('{"train_records": 40}')
    _write(ablate / "depth-3", "more", 10, [("A", 1, 2, 1, 4.0), ("B", 1, 2, 1, 4.0)])
    train = tmp_path / "train"
    train.mkdir()
    (train / "metrics.json").write_text('{"train_records": 80}')
    t = ablation_table(hard, ablate, train)
    assert len(t) == 2 + 2 + 1 + 1  # MCTS-10/50, MORE-10/50 (all data), MORE-10 on half, MORE-10 depth 3
    half = t[(t["data_fraction"] == 0.5)].iloc[0]
    assert half["train_records"] == 40 and half["actions_per_case"] == 4.0 and half["time_s"] == 2.5
    deep = t[t["depth"] == 3].iloc[0]
    assert deep["train_records"] == 80 and deep["actions_per_case"] == 2.0
    assert math.isnan(t[t["method"] == "MCTS"].iloc[0]["data_fraction"])


def test_the_grasp_evaluators_join_the_ablation_as_a_factor(hard, tmp_path):
    ablate = tmp_path / "ablate"
    _write(ablate / "grasp-analytic-analytic" / "hard", "mcts", 50, [("A", 1, 5, 1, 9.0), ("B", 1, 3, 1, 6.0)])
    _write(ablate / "grasp-analytic-analytic" / "hard", "more", 50, [("A", 1, 4, 1, 4.0), ("B", 1, 2, 1, 2.0)])
    t = ablation_table(hard, ablate, tmp_path / "none", grasp=("gpn_checked", "analytic"))
    combos = t.groupby(["execution_grasp", "planning_grasp"]).size().to_dict()
    assert combos == {("analytic", "analytic"): 2, ("gpn_checked", "analytic"): 4}  # main: MCTS and MORE at 10, 50
    mcts = t[(t["method"] == "MCTS") & (t["execution_grasp"] == "analytic")].iloc[0]
    assert mcts["actions_per_case"] == 4.0 and mcts["depth"] == 4 and mcts["time_s"] == 7.5
    table = grasp_table(hard.parent, ablate, ("gpn_checked", "analytic"), 50)
    assert set(table["suite"]) == {"hard"} and len(table) == 4
    # main (gpn/analytic): MCTS-50 3.00 and MORE-50 3.50 actions; ablation (analytic/analytic): 4.00 and 3.00
    assert best_grasp(table) == ("gpn_checked", "analytic")


def test_report_folder_from_hand_made_runs(hard, tmp_path):
    (hard.parent / "simple").mkdir()
    _write(hard.parent / "simple", "mcts", 50, [("E", 1, 1, 1, 0.5)])
    ablation = tmp_path / "ablation.csv"
    ablation_table(hard, tmp_path / "none", tmp_path / "none").to_csv(ablation, index=False)
    out = tmp_path / "out"
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("report", overrides=[f"evaluate={hard.parent}", f"ablation={ablation}", f"out={out}",
                                           f"ppn={tmp_path / 'none'}", f"push_data={tmp_path / 'none'}",
                                           f"params={tmp_path / 'none.yaml'}", f"real_eval={tmp_path / 'none'}",
                                           f"lifelong={tmp_path / 'none.csv'}"])
    report = build(cfg).read_text()
    for name in ("fig_actions_per_case.png", "fig_time_per_case.png", "fig_ablation.png", "table1.md",
                 "table2.md", "ablation.md"):
        assert (out / name).stat().st_size > 0, name
        assert name in report or name.endswith(".md")
    assert "| ours | MCTS-50 | 1.00 | 1.00 | 100.0% | 0 | 0.50 s |" in (out / "table2.md").read_text()
    assert "## The claim (issues 6, 17 and 28)" in report and "Every case counts" in report
    assert "go-PGN (quoted) | 2.77 | - | 99.0% | - | - | 90.0%" in report
    assert "Table III: the robot stage" in report and "No robot-stage runs" in report
    assert "## Lifelong rounds" in report and "*Placeholder:*" in report and not (out / "lifelong.md").exists()


def _rounds_csv(path: Path) -> Path:
    rows = [  # round 0: MCTS data; rounds 1, 2: MORE data, one without an evaluated case solved
        dict(round=0, planner_collect="MCTS-300", arrangements=30, new_transitions=7000, total_transitions=7000,
             train_s=250.0, collect_s=400.0, actions_per_case=3.2, time_s=2.0, completion=0.9, grasp_success=0.95,
             eval="MORE-10", cases=22, trials=1, cases_unsolved=1),
        dict(round=2, planner_collect="MORE-50", arrangements=10, new_transitions=300, total_transitions=7700,
             train_s=60.0, collect_s=30.0, actions_per_case=float("nan"), time_s=3.0, completion=0.0,
             grasp_success=float("nan"), eval="MORE-10", cases=22, trials=1, cases_unsolved=22),
        dict(round=1, planner_collect="MORE-50", arrangements=10, new_transitions=400, total_transitions=7400,
             train_s=55.0, collect_s=25.0, actions_per_case=2.9, time_s=1.5, completion=1.0, grasp_success=1.0,
             eval="MORE-10", cases=22, trials=1, cases_unsolved=0)]
    pd.DataFrame(rows).to_csv(path, index=False)
    return path


def test_lifelong_table_is_recomputed_from_rounds_csv(hard, tmp_path):
    rounds = _rounds_csv(tmp_path / "rounds.csv")
    table = lifelong_table(pd.read_csv(rounds))
    assert list(table["round"]) == [0, 1, 2]
    assert list(table["actions_vs_0"].round(9)[:2]) == [0.0, -0.3] and math.isnan(table["actions_vs_0"].iloc[2])
    assert list(table["time_vs_0"]) == [1.0, 0.75, 1.5]
    text = lifelong_markdown(table)
    assert ("| 1 | MORE-50 | 10 | 400 | 7400 | 25 s | 55 s | MORE-10, 22 x 1 | 2.90 | -0.30 | 1.50 s | 0.75 x | "
            "100.0% | 100.0% |") in text
    assert "| 0 | MCTS-300 | 30 | 7000 | 7000 | 400 s | 250 s | MORE-10, 22 x 1 | 3.20 | +0.00 | 2.00 s | 1.00 x |" \
        in text
    assert "| 2 | MORE-50 | 10 | 300 | 7700 | 30 s | 60 s | MORE-10, 22 x 1 | - | - | 3.00 s | 1.50 x | 0.0% | - |" \
        in text
    out = tmp_path / "out"
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("report", overrides=[f"evaluate={hard.parent}", f"ablation={tmp_path / 'none.csv'}",
                                           f"out={out}", f"ppn={tmp_path / 'none'}", f"push_data={tmp_path / 'none'}",
                                           f"params={tmp_path / 'none.yaml'}", f"real_eval={tmp_path / 'none'}",
                                           f"lifelong={rounds}"])
    report = build(cfg).read_text()
    assert (out / "lifelong.md").read_text() == text and text in report and "*Placeholder:*" not in report


def test_paper_check_lists_every_unsolved_case_and_its_ending(tmp_path):
    from reports.paper_check import main

    runs = tmp_path / "runs"
    _write(runs, "more", 10, [("A", 1, 3, 1, 1.0, "p 1 2 3 4;g 1 2 3"), ("B", 1, 2, 1, 1.0, "g 1 2 3")])
    _write(runs, "ppn", 0, [("A", 0, 15, 0, 1.0, "p 1 2 3 4"), ("B", 1, 2, 1, 1.0, "g 1 2 3")])
    main(str(runs), str(tmp_path / "out"))
    text = (tmp_path / "out" / "REPORT.md").read_text()
    assert "- PPN: unsolved A (action_cap)" in text and "- MORE-10: unsolved none" in text
    assert "| MORE-10 |" in text and "50.0%" in text


def test_novel_table_and_checks_pair_each_perception_with_the_reconstruction(tmp_path):
    """Table IV (reports/novel.py, ``make novel-check``): a row per perception, and the issue's verdicts
    judged case by case: MORE-10 on reconstructions 0.5 actions above the truth passes, the library's
    unsolved case (its 15 actions plus the 15-action cap) makes the reconstruction's fewer actions a pass."""
    from reports.novel_check import main

    runs = tmp_path / "novel"
    _write(runs / "truth", "more", 10, [("A", 1, 2, 1, 1.0, "p 1 2 3 4;g 1 2 3"), ("B", 1, 2, 1, 1.0, "g 1 2 3")])
    _write(runs / "reconstruct", "more", 10, [("A", 1, 3, 1, 1.0, "p 1 2 3 4;g 1 2 3"), ("B", 1, 2, 1, 1.0, "g 1 2 3")])
    _write(runs / "library", "more", 10, [("A", 0, 15, 0, 1.0, "p 1 2 3 4"), ("B", 1, 2, 1, 1.0, "g 1 2 3")])
    main(str(runs), str(tmp_path / "out"))
    text = (tmp_path / "out" / "REPORT.md").read_text()
    assert all(f"| {p} | MORE-10 |" in text for p in ("truth", "reconstruct", "library"))
    assert "| MORE-10 on reconstructions within +0.5 actions of the true shapes | yes | 2.50 vs 2.00" in text
    assert "| MORE-10 on reconstructions fewer actions than the six-shape perception | yes | 2.50 vs 16.00" in text
    assert "- MORE-10 on library: unsolved A (action_cap)" in text
    _write(runs / "reconstruct2", "more", 10, [("A", 1, 4, 1, 1.0, "g 1 2 3"), ("B", 1, 2, 1, 1.0, "g 1 2 3")])
    (runs / "reconstruct" / "more-10" / "episodes.csv").write_text(
        (runs / "reconstruct2" / "more-10" / "episodes.csv").read_text())  # one action more on A: +1.0
    main(str(runs), str(tmp_path / "out"))
    assert "| MORE-10 on reconstructions within +0.5 actions of the true shapes | **no** |" in (
        tmp_path / "out" / "REPORT.md").read_text()


def test_the_ppn_edge_report_sets_each_pipeline_run_beside_the_studys(tmp_path, monkeypatch):
    """``make ppn-edge-study``'s report: a row per network and run, the unsolved cases named, every case
    counted; a suite neither network played has no row."""
    from reports.ppn_edge import main

    monkeypatch.chdir(tmp_path)
    _write(tmp_path / "runs/evaluate/hard", "ppn", 0, [("c0", 1, 2, 1, 0.2), ("c1", 0, 15, 0, 0.2)])
    _write(tmp_path / "study/eval/hard", "ppn", 0, [("c0", 1, 2, 1, 0.2), ("c1", 1, 2, 1, 0.2)])
    main("study", "out")
    text = (tmp_path / "out" / "REPORT.md").read_text()
    assert "| hard | PPN | pipeline | 2.00 | 16.00 | 50.0% | c1 | 2 x 1 |" in text, text
    assert "| hard | PPN | + edge data | 2.00 | 2.00 | 100.0% | none | 2 x 1 |" in text
    assert "| simple |" not in text


def test_novel_check_judges_the_suites_hardness_by_mcts50_counting_every_case(tmp_path):
    """``make novel-check``'s hardness section: MCTS-50 on the novel suite against MCTS-50 on the hard
    suite, at least as hard when its completion is no higher and its counted actions (an unsolved case
    charged its actions plus the cap) are not lower by more than 2 standard errors of the difference: the
    novel suite's unsolved case makes it the harder one although its solved case took fewer actions;
    solving it turns the verdict; half an action fewer within the noise passes, which the means alone
    would not."""
    from reports.novel_check import main

    runs = tmp_path / "novel"
    _write(runs / "reconstruct", "more", 10, [("A", 1, 2, 1, 1.0, "g 1 2 3")])
    _write(runs / "hardness", "mcts", 50, [("A", 1, 2, 1, 5.0, "p 1 2 3 4;g 1 2 3"), ("B", 0, 15, 0, 9.0, "p 1 2 3 4")])
    _write(tmp_path / "hard", "mcts", 50, [("C", 1, 4, 1, 5.0, "p 1 2 3 4;g 1 2 3"), ("D", 1, 4, 1, 5.0, "g 1 2 3")])
    main(str(runs), str(tmp_path / "out"), str(tmp_path / "hard" / "mcts-50"))
    text = (tmp_path / "out" / "REPORT.md").read_text()
    # counted actions per case: novel A 2, B 15 + 15 (SE 14.00 over the two), generated C and D 4 (SE 0)
    assert "| novel hard | MCTS-50 | 16.00 | 14.00 | 2.00 | 50.0% | 1 |" in text, text
    assert "| generated hard | MCTS-50 | 4.00 | 0.00 | 4.00 | 100.0% | 0 |" in text
    assert ("At least as hard for MCTS-50: yes (completion 50.0% against 100.0%, no higher needed; counted actions "
            "16.00 against 4.00, +12.00 +- 14.00 (SE)") in text
    _write(runs / "solved", "mcts", 50, [("A", 1, 2, 1, 5.0, "g 1 2 3"), ("B", 1, 3, 1, 9.0, "g 1 2 3")])
    solved = (runs / "solved" / "mcts-50" / "episodes.csv").read_text()
    (runs / "hardness" / "mcts-50" / "episodes.csv").write_text(solved)
    main(str(runs), str(tmp_path / "out"), str(tmp_path / "hard" / "mcts-50"))
    text = (tmp_path / "out" / "REPORT.md").read_text()
    # counted 2.5 (SE 0.5 over A 2, B 3) against 4.0 (SE 0): 1.5 lower, more than 2 SE of the difference
    assert ("At least as hard for MCTS-50: **no** (completion 100.0% against 100.0%, no higher needed; counted "
            "actions 2.50 against 4.00, -1.50 +- 0.50 (SE)") in text
    assert "By the means alone: **no**" in text
    _write(runs / "near", "mcts", 50, [("A", 1, 3, 1, 5.0, "g 1 2 3"), ("B", 1, 4, 1, 9.0, "g 1 2 3")])
    near = (runs / "near" / "mcts-50" / "episodes.csv").read_text()
    (runs / "hardness" / "mcts-50" / "episodes.csv").write_text(near)
    main(str(runs), str(tmp_path / "out"), str(tmp_path / "hard" / "mcts-50"))
    text = (tmp_path / "out" / "REPORT.md").read_text()
    # 3.5 (SE 0.5) against 4.0: 0.5 lower, within 2 SE; the means alone say no
    assert "At least as hard for MCTS-50: yes" in text and "-0.50 +- 0.50 (SE)" in text
    assert "By the means alone: **no**" in text
