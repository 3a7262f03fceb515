"""The report rebuilt from hand-made evaluation runs: every number recomputed from episodes.csv,
the paper's rows beside ours, the targets judged from the same numbers, the ablation table, and the
report folder with its figures (no stage output needed)."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd
import pytest
from hydra import compose, initialize_config_dir

from more.evaluation.results import ablation_table, best_grasp, find_runs, grasp_table, paired_difference, pick
from reports import paper
from reports.build import build
from reports.tables import lifelong_markdown, lifelong_table, markdown, must_reach, results_table, table_runs

ROOT = Path(__file__).resolve().parents[1]


def _episodes(planner: str, budget: int, rows: list[tuple[str, int, int, int, float]]) -> pd.DataFrame:
    """rows: (case, completed, actions, grasp attempts, seconds); one success per completed trial."""
    out = []
    for k, (case, done, actions, attempts, secs) in enumerate(rows):
        out.append(dict(case=case, trial=k, seed=k, planner=planner, budget=budget, completed=done,
                        num_actions=actions, num_pushes=actions - attempts, grasp_attempts=attempts,
                        grasp_successes=done, plan_s=secs * 0.9, exec_s=secs * 0.1, total_s=secs))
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
    text = markdown(results_table(runs, paper.TABLE_I))
    assert "| ours | MCTS-50 | 3.00 | 10.50 s | 100.0% | 83.3% | 2 x 2 |" in text
    assert "| paper | MORE-50 | 2.61 | 82.00 s | 100.0% | 99.2% | - |" in text


def test_table_falls_back_to_the_largest_budget(hard):
    assert [r.label for r in table_runs(hard, 20)] == ["MORE-50", "MCTS-50", "PPN"]
    assert pick(find_runs(hard), "mcts").budget == 50 and pick(find_runs(hard), "mcts", 7) is None


def test_targets_are_judged_from_the_same_numbers(hard):
    d, se, n = paired_difference(pick(find_runs(hard), "more", 10), pick(find_runs(hard), "mcts", 50))
    assert (d, n) == (pytest.approx(-0.5), 2) and se == pytest.approx(0.5)  # A: 3 - 4, B: 2 - 2
    checks = {claim: (met, numbers) for claim, met, numbers in must_reach(hard)}
    met, numbers = checks["MORE-10 needs no more actions than MCTS-50 (within 2 paired standard errors)"]
    assert met is True and numbers.endswith("paired difference -0.50 +- 0.50 (SE) over 2 cases")
    met, numbers = checks["MORE-10 time <= 0.3 x MCTS-50"]
    assert met is True and numbers == "1.50 s vs 10.50 s = 0.14 x"
    met, numbers = checks["MORE-50 time <= 0.5 x MCTS-50"]
    assert met is True and numbers == "5.00 s vs 10.50 s = 0.48 x"
    met, numbers = checks["MORE-50 equal or fewer actions than MCTS-50"]  # A 5 - 4, B 2 - 2
    assert met is False and numbers == "3.50 vs 3.00; paired difference +0.50 +- 0.50 (SE) over 2 cases"
    assert checks["PPN fastest"][0] is True
    met, numbers = checks["PPN alone: <= 4.0 actions per case and >= 95 % completion (paper: 3.68 / 100%)"]
    assert met is False and numbers == "11.50 actions, 75.0% completion"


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
    assert "| ours | MCTS-50 | 1.00 | 0.50 s |" in (out / "table2.md").read_text()
    assert "go-PGN (quoted) | 2.77 | - | 99.0% | 90.0%" in report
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
