"""The DVC pipeline: params.yaml is conf/pipeline.yaml composed (what `dvc exp run` would write),
every stage command composes with its entry point's Hydra config, the profiles scale as documented
(the lifelong rounds chained), and the tiny profile runs the whole pipeline (`dvc exp run -S
profile=tiny`) in a temporary copy, producing the report and every figure, with `dvc status` clean
right after."""

from __future__ import annotations

import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

from pipelines.params import compose_params

ROOT = Path(__file__).resolve().parents[1]
CONFIG_OF = {"pipelines.ablate": "ablate", "reports.build": "report", "pipelines.lifelong_rounds": "lifelong"}
FIGURES = ("fig_actions_per_case.png", "fig_time_per_case.png", "fig_ablation.png", "fig_ppn_io.png",
           "fig_tree.png", "fig_ppn_labels.png")


def profile(name: str) -> dict:
    return yaml.safe_load(compose_params([f"profile={name}"]))


def test_params_yaml_is_the_default_composition():
    assert (ROOT / "params.yaml").read_text() == compose_params(), "run `python -m pipelines.params`"


def test_the_claim_profile_changes_only_the_main_evaluations_trials():
    default, claim = profile("default"), profile("claim")
    assert claim["profile_name"] == "claim" and claim["evaluate"]["trials"] == 5 != default["evaluate"]["trials"]
    assert {**claim["evaluate"], "trials": None} == {**default["evaluate"], "trials": None}
    rest = set(default) - {"evaluate", "profile_name"}  # so `make claim` keeps every other stage of the default run
    assert set(claim) - {"evaluate", "profile_name"} == rest and all(claim[k] == default[k] for k in rest)


def test_profiles_scale_as_documented():
    tiny, default, full, paper = (profile(n) for n in ("tiny", "default", "full", "paper"))
    assert [p["profile_name"] for p in (tiny, default, full, paper)] == ["tiny", "default", "full", "paper"]
    assert tiny["collect_push"]["arrangements"] < default["collect_push"]["arrangements"] < 63
    assert tiny["evaluate"]["limit"] > 0 and default["evaluate"]["limit"] == 0
    assert full["evaluate"]["trials"] == 5 and full["collect_push"] == default["collect_push"]
    assert default["evaluate"]["budgets"] == [10, 50] and full["evaluate"]["budgets"] == [10, 20, 50]
    assert paper["collect_push"]["arrangements"] == 63 and paper["collect_push"]["trials"] == 5
    assert (paper["train_ppn"]["stage1_epochs"], paper["train_ppn"]["stage2_epochs"]) == (50, 20)
    assert paper["train_ppn"]["model"] == "ppn_paper" and paper["evaluate"]["budgets"] == [10, 20, 50]
    assert (default["real_eval"]["cases"], default["real_eval"]["trials"], full["real_eval"]["trials"]) == (6, 1, 5)
    assert tiny["real_eval"]["cases"] < default["real_eval"]["cases"]
    lifelong = [p["lifelong"] for p in (tiny, default, full, paper)]
    assert [len(ll["rounds"]) for ll in lifelong] == [1, 1, 3, 3] and [ll["last"] for ll in lifelong] == [1, 1, 3, 3]
    assert tiny["lifelong"]["arrangements"] == 1 and tiny["lifelong"]["limit"] == 1
    assert 6 <= default["lifelong"]["arrangements"] <= 10 and default["lifelong"]["epochs"] == 1
    assert default["lifelong"]["limit"] == 0 and paper["lifelong"]["arrangements"] > default["lifelong"]["arrangements"]
    for p in (tiny, default, full, paper):
        ll = p["lifelong"]
        assert ll["eval_budget"] in p["evaluate"]["budgets"]  # round 0's row: the main evaluation of MORE-N
        assert sorted(ll["rounds"], key=int) == [str(k) for k in range(1, ll["last"] + 1)]
        for k, item in ll["rounds"].items():  # each round from the one before, on every dataset so far
            k = int(k)
            data = ["runs/push_data"] + [f"runs/lifelong/round-{j}/data" for j in range(1, k)]
            assert item["prev"] == ("runs/train_ppn/stage2" if k == 1 else f"runs/lifelong/round-{k - 1}/ppn")
            assert item["data"] == "[" + ",".join(data) + "]" and item["last_data"] == data[-1]


def _stage_commands() -> dict[str, list[str]]:
    from dvc.repo import Repo  # noqa: PLC0415

    with Repo(str(ROOT)) as repo:
        return {s.addressing: s.cmd if isinstance(s.cmd, list) else [s.cmd] for s in repo.index.stages}


def test_every_stage_command_composes_with_its_config():
    commands = _stage_commands()
    expected = {"collect_grasp", "train_gpn", "collect_push", "train_ppn_stage1", "train_ppn_stage2", "ablate",
                "report", "evaluate_mcts@hard-50", "evaluate_more@simple-10", "evaluate_ppn@hard",
                "ablate_train@0.25", "ablate_more@0.25-10", "demo@more", "real_eval@more-10",
                "real_eval@ppn-0", "lifelong@1", "lifelong_rounds"}
    ablate = OmegaConf.load(ROOT / "params.yaml").ablate  # the default profile runs no depth ablation, tiny does
    expected |= {f"ablate_depth@{d}-{b}" for d in ablate.depths for b in ablate.depth_budgets}
    assert expected <= set(commands)
    assert not any(n.startswith("ablate_depth@") for n in commands) or ablate.depths
    composed = 0
    for name, cmds in commands.items():
        for cmd in cmds:
            argv = shlex.split(cmd)
            if argv[:2] != ["python", "-m"] or not argv[2].startswith(("pipelines.", "reports.")):
                continue
            config = CONFIG_OF.get(argv[2], argv[2].split(".")[1])
            with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
                cfg = compose(config, overrides=argv[3:])
            OmegaConf.to_container(cfg, resolve=True)  # every interpolation resolves
            composed += 1
            if name.startswith("evaluate_more@hard-50"):
                assert cfg.planner.name == "more" and cfg.planner.budget == 50 and cfg.out.endswith("hard/more-50")
            if name == "lifelong@1":
                assert (cfg.round, cfg.prev, list(cfg.data)) == (1, "runs/train_ppn/stage2", ["runs/push_data"])
                assert cfg.out == "runs/lifelong/round-1"
                assert cfg.collect.planner.name == "more" and cfg.collect.planner.budget == 50
                assert cfg.collect.planner.prior.model_dir == "runs/train_ppn/stage2" and cfg.collect.base == 30
                assert cfg.evaluate.planner.budget == 10 and cfg.evaluate.planner.prior.model_dir == cfg.out + "/ppn"
            if name == "lifelong_rounds":
                assert cfg.table.last == 1 and cfg.table.out == "runs/lifelong/rounds.csv"
                assert cfg.round0.eval == "runs/evaluate/hard/more-10"
            if name == "real_eval@mcts-10":
                assert cfg.planner.name == "mcts" and cfg.planner.budget == 10 and cfg.limit == 6
                assert cfg.robot._target_.endswith("SimRealRobot") and cfg.out == "runs/real_eval/mcts-10"
    assert composed >= len(expected)


def _copy_project(dest: Path) -> None:
    """The working tree as a fresh clone would have it (tracked + untracked, not ignored)."""
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"], cwd=ROOT,
                           capture_output=True, text=True, check=True).stdout.split("\0")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)
    git = ["git", "-c", "user.email=ci@example.com", "-c", "user.name=ci"]
    for args in (["init", "-q"], ["add", "-A"], ["commit", "-qm", "copy"]):
        subprocess.run(git + args, cwd=dest, check=True, capture_output=True)


def test_tiny_profile_runs_the_whole_pipeline(tmp_path):
    if shutil.which("git") is None:
        pytest.skip("git is needed for a DVC project")
    project = tmp_path / "project"
    _copy_project(project)
    identity = {f"GIT_{who}_{what}": value for who in ("AUTHOR", "COMMITTER")
                for what, value in (("NAME", "ci"), ("EMAIL", "ci@example.com"))}  # exp run commits refs
    env = dict(os.environ, DVC_NO_ANALYTICS="1", PYTHONUNBUFFERED="1", **identity,
               PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}")

    def dvc(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([str(Path(sys.executable).parent / "dvc"), *args], cwd=project, env=env,
                              capture_output=True, text=True)

    r = dvc("exp", "run", "-S", "profile=tiny")
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    assert yaml.safe_load((project / "params.yaml").read_text())["profile_name"] == "tiny"
    out = project / "reports" / "out"
    report = (out / "REPORT.md").read_text()
    for name in FIGURES:
        assert (out / name).stat().st_size > 1000, name
        assert f"]({name})" in report, name
    assert "Profile **tiny**" in report and "| ours | MORE-6 |" in report and "| paper | MCTS-50 | 2.69" in report
    table3 = (out / "table3.md").read_text()  # the robot stage fed Table III
    assert "| ours | MORE-10 |" in table3 and "| ours | PPN |" in table3 and "| paper | MCTS-10 | 3.67" in table3
    assert "MORE-10 completes all cases" in report
    round1 = project / "runs" / "lifelong" / "round-1"  # the lifelong round: data, fine-tuned PPN, evaluation
    assert len(list((round1 / "data").glob("train-004-s*"))) == 2 and (round1 / "ppn" / "model.pt").is_file()
    assert len(pd.read_csv(round1 / "eval" / "episodes.csv")) == 1
    rounds = pd.read_csv(project / "runs" / "lifelong" / "rounds.csv")
    assert list(rounds["round"]) == [0, 1] and list(rounds["planner_collect"]) == ["MCTS-20", "MORE-10"]
    assert rounds["total_transitions"].iloc[1] == rounds["new_transitions"].sum()
    assert (rounds["cases"] == 1).all() and (rounds["eval"] == "MORE-3").all()
    assert "## Lifelong rounds" in report and "| 1 | MORE-10 | 1 |" in report and "| 0 | MCTS-20 | 4 |" in report
    assert (out / "lifelong.md").is_file()
    status = dvc("status")
    assert status.returncode == 0 and "up to date" in status.stdout, status.stdout
    metrics = dvc("metrics", "show")
    assert metrics.returncode == 0 and "runs/evaluate/hard/more-6/summary.json" in metrics.stdout
    assert "runs/real_eval/more-10/perception.json" in metrics.stdout
    assert "runs/lifelong/round-1/eval/summary.json" in metrics.stdout
    plots = dvc("plots", "show", "-o", str(tmp_path / "plots"))
    assert plots.returncode == 0 and (tmp_path / "plots" / "index.html").is_file(), plots.stderr
    assert undeclared(project) == [], "files the stages wrote that no stage declares"


def undeclared(project: Path) -> list[str]:
    """Files under ``runs/`` that no stage of the project declares as an output, a metric or a plot
    (Hydra's run folders and the generated-suite cache, ``runs/cases``, aside)."""
    from dvc.repo import Repo  # noqa: PLC0415

    with Repo(str(project)) as repo:
        declared = [project / str(o.def_path) for s in repo.index.stages for o in s.outs]
    return sorted(str(f.relative_to(project)) for f in (project / "runs").rglob("*")
                  if f.is_file() and ".hydra-run" not in f.parts and f.parts[len(project.parts) + 1] != "cases"
                  and not any(f == d or d in f.parents for d in declared))
