"""The DVC pipeline: params.yaml is conf/pipeline.yaml composed (what `dvc exp run` would write),
every stage command composes with its entry point's Hydra config, an entry point run by hand plays what
its stage plays (its defaults are the profile's, under every profile) and writes under runs/manual/, no
stage config takes a profile value its command does not pass, the profiles scale as documented (the
lifelong rounds chained), and the tiny profile runs the whole pipeline (`dvc exp run -S profile=tiny`)
in a temporary copy with the default profile's grasp evaluators, producing the report and every figure,
with `dvc status` clean right after, and again after every command the README documents."""

from __future__ import annotations

import ast
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from functools import cache
from pathlib import Path

import pandas as pd
import pytest
import yaml
from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf
from rerun_server import headless_server

from more.infra.resume import read_header
from more.infra.stamp import file_digest
from more.viz import rerun_executable
from more.viz.view import live_url
from pipelines.params import compose_params

ROOT = Path(__file__).resolve().parents[1]
CONFIG_OF = {"pipelines.ablate": "ablate", "reports.build": "report", "pipelines.lifelong_rounds": "lifelong"}
FIGURES = ("fig_actions_per_case.png", "fig_time_per_case.png", "fig_ablation.png", "fig_ppn_io.png",
           "fig_tree.png", "fig_ppn_labels.png")
PROFILES = ("default", "tiny", "full", "paper", "claim")
TIME = ["plan_s", "exec_s", "total_s"]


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
    # Table IV: MORE-10 under the three perceptions by default; full adds MCTS-10 and the PPN on every novel case
    runs = {p["profile_name"]: p["novel"]["runs"] for p in (tiny, default, full)}
    assert {r["perception"] for r in runs["default"].values()} == {"truth", "reconstruct", "library"}
    assert {r["planner"] for r in runs["default"].values()} == {"more"} and len(runs["full"]) == 9
    assert tiny["novel"]["cases"] < default["novel"]["cases"] < full["novel"]["cases"] == 22
    # CI plays what the report plays: the default's grasp evaluators, fewer actions per episode
    assert tiny["grasp"] == default["grasp"] == {"execution": "gpn_checked", "planning": "gpn_checked"}
    assert tiny["episode"]["max_actions"] < default["episode"]["max_actions"] == 15
    assert all(p["evaluate"]["record"] == p["real_eval"]["record"] == "none" for p in (tiny, default, full, paper))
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
                "real_eval@ppn-0", "lifelong@1", "lifelong_rounds", "novel_eval@more-reconstruct",
                "novel_eval@more-library", "novel_eval@more-truth"}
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
            if name == "novel_eval@more-reconstruct":
                assert cfg.perception._target_ == "more.robot.reconstruct.ReconstructionConfig"
                assert cfg.cases.suite == "novel_hard" and cfg.limit == 3 and cfg.record == "first"
                assert cfg.out == "runs/novel/reconstruct/more-10"
            if name == "real_eval@mcts-10":
                assert cfg.planner.name == "mcts" and cfg.planner.budget == 10 and cfg.limit == 6
                assert cfg.robot._target_.endswith("SimRealRobot") and cfg.out == "runs/real_eval/mcts-10"
    assert composed >= len(expected)


# A hand run plays what its stage plays. For each entry point, the overrides of its stage commands that
# carry a params value it defaults to (conf/<config>.yaml interpolates the profile's): leaving them out of
# the command changes nothing. COMMON holds those of every entry point that has the key.
COMMON = {"seed": "seed", "device": "device", "executor": "executor", "episode.max_actions": "episode.max_actions",
          "grasp@grasp.execution": "grasp.execution", "grasp@grasp.planning": "grasp.planning"}
LIFELONG = {"collect.base": "collect_push.arrangements", "collect.arrangements": "lifelong.arrangements",
            "collect.switches": "lifelong.switches", "collect.trials": "lifelong.trials",
            "collect.planner.budget": "lifelong.budget", "collect.workers": "lifelong.workers",
            "collect.executor": "executor", "train.epochs": "lifelong.epochs",
            "evaluate.planner.budget": "lifelong.eval_budget", "evaluate.limit": "lifelong.limit",
            "evaluate.trials": "lifelong.eval_trials"}
DEFAULTS = {
    "pipelines.collect_grasp": {"scenes": "collect_grasp.scenes"},
    "pipelines.train_gpn": {"train.epochs": "train_gpn.epochs"},
    "pipelines.gpn_eval": {"scenes": "gpn_eval.scenes", "post_checks": "gpn_eval.post_checks"},
    "pipelines.collect_push": {"cases.n_cases": "collect_push.arrangements", "switches": "collect_push.switches",
                               "trials": "collect_push.trials", "planner.budget": "collect_push.budget",
                               "workers": "collect_push.workers"},
    "pipelines.train_ppn": {"model": "train_ppn.model", "train.epochs": ("train_ppn.stage1_epochs",
                                                                         "train_ppn.stage2_epochs"),
                            "train.validate_epochs": "train_ppn.stage1_validate_epochs"},
    "pipelines.evaluate": {"trials": "evaluate.trials", "limit": "evaluate.limit", "record": "evaluate.record",
                           "workers": "evaluate.workers"},
    "pipelines.real_eval": {"cases": "real_eval.suite", "limit": "real_eval.cases", "trials": "real_eval.trials",
                            "record": "real_eval.record"},
    "pipelines.demo": {"planner.budget": "demo.budget"},
    "pipelines.lifelong": LIFELONG,
    "pipelines.lifelong_rounds": LIFELONG,
    "pipelines.ablate": {"grasp.execution": "grasp.execution", "grasp.planning": "grasp.planning"},
}
# Overrides that carry a params value the entry point does not default to: where the work runs (params'
# ray_address `local` is conf/ray/local.yaml's address null, a Ray instance for the run, spelt for DVC) and
# the stage's own knobs (an ablation cell's trials, suite and budget are the ablation's, the entry point's
# are the main evaluation's; the rounds table's last round is the chain's, a hand run's its own round).
WHERE = {"ray.address"}
STAGE_KNOBS = {("ablate_more", "trials"), ("ablate_more", "cases"), ("ablate_depth", "trials"),
               ("ablate_depth", "cases"), ("ablate_grasp", "trials"), ("ablate_grasp", "planner.budget"),
               ("ablate", "main_runs"), ("lifelong_rounds", "table.last"),
               ("novel_eval", "cases"), ("novel_eval", "limit"), ("novel_eval", "trials")}  # Table IV's suite


@cache
def rendered(name: str) -> dict[str, list[str]]:
    """Every stage's commands as DVC renders dvc.yaml under profile ``name``'s params (a scratch project)."""
    from dvc.repo import Repo  # noqa: PLC0415

    scratch = Path(tempfile.mkdtemp(prefix=f"render-{name}-"))
    try:
        shutil.copy(ROOT / "dvc.yaml", scratch / "dvc.yaml")
        (scratch / "params.yaml").write_text(compose_params([f"profile={name}"]))
        Repo.init(str(scratch), no_scm=True).close()
        with Repo(str(scratch)) as repo:
            return {s.name: s.cmd if isinstance(s.cmd, list) else [s.cmd] for s in repo.index.stages}
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


@cache
def templates() -> dict[str, list[str]]:
    """dvc.yaml's command templates by stage (``${...}`` as written), foreach/matrix stages by their name."""
    out = {}
    for name, stage in yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"].items():
        cmd = stage["cmd"] if "cmd" in stage else stage["do"]["cmd"]
        out[name] = cmd if isinstance(cmd, list) else [cmd]
    return out


@cache
def profile_keys() -> frozenset[str]:
    """The top-level keys a profile sets (params.yaml's, less conf/pipeline.yaml's own)."""
    own = set(OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "pipeline.yaml"))) - {"defaults"}
    return frozenset(set(yaml.safe_load(compose_params())) - own)


@cache
def reads(module: str) -> frozenset[tuple[str, ...]]:
    """The config paths an entry point reads (``cfg.grasp``, ``c.evaluate.planner``): attribute chains on
    its config (``cfg``; ``c``, a round's copy) in its module and in the functions it imports from
    other pipelines modules."""
    def chains(tree: ast.AST) -> set[tuple[str, ...]]:
        inner = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
        found = set()
        for node in ast.walk(tree):
            parts, n = [], node
            while id(node) not in inner and isinstance(n, ast.Attribute):  # the longest chain only
                parts, n = [n.attr, *parts], n.value
            if parts and isinstance(n, ast.Name) and n.id in ("cfg", "c"):
                found.add(tuple(parts))
        return found

    tree = ast.parse(ROOT.joinpath(*module.split(".")).with_suffix(".py").read_text())
    found = chains(tree)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("pipelines."):
            names = {a.name for a in node.names}
            other = ast.parse(ROOT.joinpath(*node.module.split(".")).with_suffix(".py").read_text())
            for fn in ast.walk(other):
                if isinstance(fn, ast.FunctionDef) and fn.name in names:
                    found |= chains(fn)
    return frozenset(found)


def view(cfg: dict, module: str) -> dict:
    """What of a composed config an entry point runs on: the resolved node at every path it reads
    (``trials``, resolved from the profile's ``${evaluate.trials}``; ``grasp``; ``episode``). Every
    config includes the whole profile; the sections an entry point never reads are no settings of it."""
    out = {}
    for chain in reads(module):
        node, path = cfg, []
        for part in chain:
            if not (isinstance(node, dict) and part in node):
                break
            node, path = node[part], [*path, part]
        if path:
            out[".".join(path)] = node
    return out


def differences(a: dict, b: dict, where: str = "") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        return [d for k in sorted(set(a) | set(b), key=str)
                for d in differences(a.get(k, "<none>"), b.get(k, "<none>"), f"{where}.{k}" if where else str(k))]
    return [] if a == b else [f"{where}: {a!r} != {b!r}"]


def resolved(config: str, overrides: list[str]) -> dict:
    """The composed config, resolved (inside an ``initialize_config_dir`` of conf/)."""
    return OmegaConf.to_container(compose(config, overrides=list(overrides)), resolve=True)


def config_of(module: str) -> str:
    return CONFIG_OF.get(module, module.split(".")[1])


def _carried(values) -> tuple[str, ...]:
    return (values,) if isinstance(values, str) else tuple(values or ())


def hand_command(stage: str, template: str, command: str) -> list[str]:
    """The stage's command as one types it by hand: without the overrides that carry a value its entry
    point defaults to (DEFAULTS, COMMON); every other override (the item's, literals, STAGE_KNOBS) kept."""
    words, given = shlex.split(template), shlex.split(command)
    assert len(words) == len(given), f"{stage}: a value with a space in `{command}`"
    module = words[2]
    defaults = {**COMMON, **DEFAULTS.get(module, {})}
    kept = []
    for word, value in zip(words[3:], given[3:], strict=True):
        key, _, raw = word.partition("=")
        if "${" not in raw or "${item" in raw or "${key}" in raw:
            kept.append(value)  # a literal or the item's: the stage's identity
            continue
        m = re.fullmatch(r"\$\{([\w.]+)\}", raw)
        if m and m.group(1) in _carried(defaults.get(key)):
            continue  # the entry point's own default
        assert key in WHERE or (stage.split("@")[0], key) in STAGE_KNOBS, (
            f"{stage}: `{word}` carries a params value: make it {module}'s default (conf/ and DEFAULTS) or a "
            f"STAGE_KNOB")
        kept.append(value)
    return ["python", "-m", module, *kept]


def python_commands(stages: dict[str, list[str]]):
    """(stage, template, command) of every `python -m pipelines.*|reports.*` command."""
    for name, cmds in stages.items():
        for template, cmd in zip(templates()[name.split("@")[0]], cmds, strict=True):
            argv = shlex.split(cmd)
            if argv[:2] == ["python", "-m"] and argv[2].startswith(("pipelines.", "reports.")):
                yield name, template, cmd


@pytest.mark.parametrize("name", PROFILES[:4])  # claim: default's but evaluate.trials
def test_a_hand_run_plays_what_its_stage_plays(name):
    """Under every profile, each stage command without the overrides its entry point defaults to
    (``profile=<name>`` instead) composes the same settings: the profile's are every entry point's
    defaults, so none can drift from the report's rows."""
    seen, commands = set(), list(python_commands(rendered(name)))
    profile_keys()  # composes params (a Hydra context of its own) before this one
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for stage, template, cmd in commands:
            module, hand = shlex.split(cmd)[2], hand_command(stage, template, cmd)
            ran = resolved(config_of(module), shlex.split(cmd)[3:])
            if "profile_name" in ran and name != "default":
                hand.append(f"profile={name}")
            typed = resolved(config_of(module), hand[3:])
            gaps = differences(view(typed, module), view(ran, module))
            assert not gaps, f"{stage}: `{shlex.join(hand)}` differs from its stage:\n  " + "\n  ".join(gaps[:10])
            seen.add(stage.split("@")[0])
    assert seen >= {"collect_grasp", "train_gpn", "gpn_eval", "collect_push", "train_ppn_stage1", "train_ppn_stage2",
                    "evaluate_mcts", "evaluate_more", "evaluate_ppn", "ablate_train", "ablate_more", "ablate_grasp",
                    "ablate", "lifelong", "lifelong_rounds", "real_eval", "demo", "report"}


def test_no_stage_takes_from_the_profile_what_its_command_does_not_pass():
    """conf/profile/ is no stage's file dep (tests/test_dvc_deps.py): every profile value a stage uses
    must reach it through its command (and its params). Composed under each other profile, each command
    of the default pipeline gives its entry point the same settings."""
    commands = list(python_commands(rendered("default")))
    profile_keys()
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for stage, _, cmd in commands:
            argv = shlex.split(cmd)
            base = resolved(config_of(argv[2]), argv[3:])
            if "profile_name" not in base:
                continue  # the report's config includes no profile (it reads params.yaml)
            for other in PROFILES[1:]:
                gaps = differences(view(resolved(config_of(argv[2]), [*argv[3:], f"profile={other}"]), argv[2]),
                                   view(base, argv[2]))
                assert not gaps, f"{stage} takes from profile={other}:\n  " + "\n  ".join(gaps[:10])


def test_the_hand_command_of_the_issue_composes_the_report_stage():
    """`python -m pipelines.evaluate planner=more planner.budget=10 cases=hard` (trials=1 record=none
    or not): the evaluate_more@hard-10 stage's config but its out, which is no DVC output."""
    stage = shlex.split(rendered("default")["evaluate_more@hard-10"][0])[3:]
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        ran = resolved("evaluate", stage)
        typed = [resolved("evaluate", ["planner=more", "planner.budget=10", "cases=hard", *extra])
                 for extra in ([], ["trials=1", "record=none"])]
    assert ran["out"] == "runs/evaluate/hard/more-10"
    for cfg in typed:  # ray: where the work would run with executor=ray (params' `local`, conf/ray's null)
        assert cfg["out"] == "runs/manual/evaluate/hard/more-10"
        assert not differences({**cfg, "out": None, "ray": None}, {**ran, "out": None, "ray": None})
    for role in ("execution", "planning"):
        assert ran["grasp"][role]["_target_"].endswith("GPNGrasp") and ran["grasp"][role]["post_checks"] == "stable"
    assert (ran["trials"], ran["record"], ran["seed"], ran["episode"]["max_actions"]) == (1, "none", 0, 15)


HAND_RUNS = [("collect_grasp", []), ("train_gpn", []), ("gpn_eval", []), ("collect_push", []), ("train_ppn", []),
             ("train_ppn", ["train=ppn_stage2"]), ("evaluate", []), ("evaluate", ["planner=ppn", "cases=simple"]),
             ("real_eval", []), ("demo", ["planner=more"]), ("lifelong", []), ("lifelong", ["rounds=2"]),
             ("ablate", []), ("report", [])]


def test_hand_runs_write_under_runs_manual_never_into_a_dvc_output():
    from dvc.repo import Repo  # noqa: PLC0415

    with Repo(str(ROOT)) as repo:
        pipeline = {str(o.def_path) for s in repo.index.stages for o in [*s.outs, *s.deps]
                    if str(o.def_path).startswith("runs/")}
    assert pipeline and not any(p.startswith("runs/manual") for p in pipeline)
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        for config, overrides in HAND_RUNS:
            cfg = compose(config, overrides=overrides, return_hydra_config=True)
            written = [cfg.out, *(cfg[k] for k in ("stats", "root") if k in cfg)]
            written += [cfg.table.out] if "table" in cfg else []
            written += [d for d in (cfg.hydra.run.dir, cfg.hydra.sweep.dir) if d != "." and "runs" in d]
            for path in written:
                assert str(path).startswith("runs/manual/"), f"{config} {overrides}: writes {path}"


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


class Tiny:
    """The temporary project the tiny profile ran in, and its commands."""

    def __init__(self, project: Path, env: dict[str, str]) -> None:
        self.project, self.env = project, env

    def run(self, cmd: str, timeout: float | None = None) -> subprocess.CompletedProcess:
        """``cmd`` in a shell that entered the project's environment as the README says (``source
        .venv/bin/activate``; here the environment running the tests)."""
        activate = shlex.quote(str(Path(sys.executable).parent / "activate"))
        return subprocess.run(f"source {activate} && {cmd}", shell=True, executable="/bin/bash", cwd=self.project,
                              env=self.env, capture_output=True, text=True, timeout=timeout)

    def dvc(self, *args: str) -> subprocess.CompletedProcess:
        return self.run(shlex.join(["dvc", *args]))


@pytest.fixture(scope="module")
def tiny(tmp_path_factory) -> Tiny:
    """`dvc exp run -S profile=tiny` in a fresh copy of the project (a few minutes)."""
    if shutil.which("git") is None:
        pytest.skip("git is needed for a DVC project")
    project = tmp_path_factory.mktemp("tiny") / "project"
    _copy_project(project)
    identity = {f"GIT_{who}_{what}": value for who in ("AUTHOR", "COMMITTER")
                for what, value in (("NAME", "ci"), ("EMAIL", "ci@example.com"))}  # exp run commits refs
    # One torch thread per process: the two cores are shared (collect_push's two workers, other jobs), and
    # an oversubscribed GPN forward took 885 ms against 46 ms on one thread (measured on this 2-core VM).
    venv_bin = Path(sys.executable).parent
    path = os.pathsep.join(p for p in os.environ.get("PATH", "").split(os.pathsep) if Path(p) != venv_bin)
    env = dict(os.environ, DVC_NO_ANALYTICS="1", PYTHONUNBUFFERED="1", OMP_NUM_THREADS="1", **identity,
               PATH=path)  # no environment on PATH: each command enters it (Tiny.run)
    run = Tiny(project, env)
    r = run.dvc("exp", "run", "-S", "profile=tiny")
    assert r.returncode == 0, (r.stdout + r.stderr)[-4000:]
    return run


@pytest.mark.e2e
def test_tiny_profile_runs_the_whole_pipeline(tiny, tmp_path):
    project = tiny.project
    assert yaml.safe_load((project / "params.yaml").read_text())["profile_name"] == "tiny"
    out = project / "reports" / "out"
    report = (out / "REPORT.md").read_text()
    for name in FIGURES:
        assert (out / name).stat().st_size > 1000, name
        assert f"]({name})" in report, name
    assert "Profile **tiny**" in report and "| ours | MORE-6 |" in report and "| paper | MCTS-50 | 2.69" in report
    assert "`gpn_checked` executes a grasp" in report and "`gpn_checked` decides a search's terminal states" in report
    table3 = (out / "table3.md").read_text()  # the robot stage fed Table III
    assert "| ours | MORE-10 |" in table3 and "| ours | PPN |" in table3 and "| paper | MCTS-10 | 3.67" in table3
    judged = check_verdicts(report, project / "runs")  # each claim's verdict, recomputed from the runs
    assert "MORE-10 completes all cases" in judged and "PPN fastest" in judged, judged
    round1 = project / "runs" / "lifelong" / "round-1"  # the lifelong round: data, fine-tuned PPN, evaluation
    assert len(list((round1 / "data").glob("train-004-s*"))) == 2 and (round1 / "ppn" / "model.pt").is_file()
    assert len(pd.read_csv(round1 / "eval" / "episodes.csv")) == 1
    rounds = pd.read_csv(project / "runs" / "lifelong" / "rounds.csv")
    assert list(rounds["round"]) == [0, 1] and list(rounds["planner_collect"]) == ["MCTS-20", "MORE-10"]
    assert rounds["total_transitions"].iloc[1] == rounds["new_transitions"].sum()
    assert (rounds["cases"] == 1).all() and (rounds["eval"] == "MORE-3").all()
    assert "## Lifelong rounds" in report and "| 1 | MORE-10 | 1 |" in report and "| 0 | MCTS-20 | 4 |" in report
    assert (out / "lifelong.md").is_file()
    table4 = (out / "table4.md").read_text()  # the novel objects fed Table IV, each perception a row
    assert all(f"| {p} | MORE-3 |" in table4 for p in ("truth", "reconstruct", "library")), table4
    (recording,) = (project / "runs" / "novel" / "reconstruct" / "more-3").glob("*.rrd")
    from rerun.chunk import RrdReader  # noqa: PLC0415
    entities = {c.entity_path.lstrip("/") for c in RrdReader(recording).stream()}
    assert {"world/blocks/1", "world/truth", "world/truth/blocks/1"} <= entities, sorted(entities)
    status = tiny.dvc("status")
    assert status.returncode == 0 and "up to date" in status.stdout, status.stdout
    metrics = tiny.dvc("metrics", "show")
    assert metrics.returncode == 0 and "runs/evaluate/hard/more-6/summary.json" in metrics.stdout
    assert "runs/real_eval/more-10/perception.json" in metrics.stdout
    assert "runs/lifelong/round-1/eval/summary.json" in metrics.stdout
    plots = tiny.dvc("plots", "show", "-o", str(tmp_path / "plots"))
    assert plots.returncode == 0 and (tmp_path / "plots" / "index.html").is_file(), plots.stderr
    assert undeclared(project) == [], "files the stages wrote that no stage declares"


@pytest.mark.e2e
def test_tiny_evaluations_play_the_default_profiles_gpn_checked_pair(tiny):
    """CI plays what the report plays: every evaluation of the main rows, the robot stage, the data and
    depth ablations, the lifelong round and the demos executed and planned with the trained GPN
    (post-checked), as their resume logs' stamps and the demos' saved configs record; the grasp ablation
    with its own pair."""
    runs = tiny.project / "runs"
    gpn = file_digest(runs / "train_gpn" / "model.pt")
    main = sorted(runs.glob("evaluate/*/*/episodes.jsonl"))
    assert len(main) == 10, main  # 2 suites x (MCTS-3, MCTS-6, MORE-3, MORE-6, PPN)
    logs = [*main, *runs.glob("real_eval/*/episodes.jsonl"), *runs.glob("ablate/data-*/more-*/episodes.jsonl"),
            *runs.glob("ablate/depth-*/more-*/episodes.jsonl"), runs / "lifelong/round-1/eval/episodes.jsonl"]
    assert len(logs) == 10 + 3 + 1 + 1 + 1
    for log in logs:
        settings = read_header(log)["settings"]
        assert settings["config"]["episode"]["max_actions"] == 5, log
        for role in ("execution", "planning"):
            node = settings["config"]["grasp"][role]
            assert (node["_target_"], node["post_checks"]) == ("more.learning.gpn.evaluator.GPNGrasp", "stable"), log
            if "lifelong" not in log.parts:  # the round's stamp leaves model digests to the round (its PPN)
                assert settings["inputs"][f"grasp.{role}.model_dir"] == gpn, log
    episodes = pd.concat(pd.read_csv(log.parent / "episodes.csv") for log in main)
    assert episodes["grasp_attempts"].sum() > 0, "the GPN called some state graspable"
    for log in runs.glob("ablate/grasp-*/*/*/episodes.jsonl"):
        grasp = read_header(log)["settings"]["config"]["grasp"]
        assert {grasp[r]["_target_"] for r in grasp} == {"more.world.analytic_grasp.AnalyticGrasp"}, log
    for planner in ("mcts", "more"):
        saved = yaml.safe_load((runs / "demo" / planner / ".hydra-run" / ".hydra" / "config.yaml").read_text())
        assert {saved["grasp"][r]["_target_"] for r in ("execution", "planning")} == {
            "more.learning.gpn.evaluator.GPNGrasp"}


# Every command README.md documents (its code blocks, and the commands its prose quotes): run in the
# tiny project after the pipeline (the README's command adapted to the tiny profile; None: the fixture's
# own), or skipped for the reason given. {live}: a headless rerun server's URL.
LIVE = "python -m pipelines.evaluate planner=more cases=hard limit=1 record=live out=runs/manual/live resume=false"
README_RUN = {
    "dvc exp run -S profile=tiny": None,
    "python -m pipelines.evaluate planner=more planner.budget=10 cases=hard":
        "python -m pipelines.evaluate planner=more planner.budget=10 cases=hard profile=tiny",
    "python -m pipelines.evaluate profile=tiny planner=ppn cases=simple":
        "python -m pipelines.evaluate profile=tiny planner=ppn cases=simple",
    "python -m pipelines.demo planner=more record=live":
        "python -m pipelines.demo planner=more record=live profile=tiny viewer={live}",
    LIVE: f"{LIVE} profile=tiny viewer={{live}}",
    "dvc repro": "dvc repro",
    "python -m pipelines.params profile=full && dvc repro": "python -m pipelines.params profile=tiny && dvc repro",
    # tiny's own trial count: the command's form (a value through Hydra's recomposition), nothing to rerun
    "dvc exp run -S evaluate.trials=5": "dvc exp run -S profile=tiny -S evaluate.trials=1",
    "dvc metrics show": "dvc metrics show",
    "dvc status": "dvc status",
    "dvc plots show": "dvc plots show",
}
VIEWER = "a viewer until closed (the live runs stream to a headless rerun server instead)"
OTHER_PROFILE = "another profile's pipeline (minutes to hours): the fixture runs the same on tiny"
README_SKIP = {
    "make demo": "tests/test_demo.py runs it (one case)",
    "make repro": "the set-up, then the default profile's `dvc repro`, clocked: the fixture runs the pipeline on "
                  "tiny, tests/test_repro_report.py the clock and its report",
    "make models": "copies the default profile's networks into models/ (tests/test_models.py checks them)",
    "make view": VIEWER,
    'make view RRD="runs/demo/mcts/episode-000.rrd runs/demo/more/episode-000.rrd"': VIEWER,
    "make view RRD=": VIEWER,
    "python -m more.viz.view a.rrd b.rrd": VIEWER,
    "make view-web": VIEWER,
    "make view-web RRD=": VIEWER,
    "ssh -N -L 9090:127.0.0.1:9090 -L 9876:127.0.0.1:9876 user@box": "another machine",
    "make setup TORCH_INDEX=https://download.pytorch.org/whl/cu128": "installs a CUDA torch",
    "make setup": "the set-up this test runs in",
    "make constraints": "rewrites constraints.txt from the environment",
    "dvc exp run -S profile=paper -S device=cuda": "the paper's scale on a GPU",
    "dvc exp run -S profile=paper -S executor=ray -S ray_address=auto -S collect_push.workers=64": "a Ray cluster",
    "dvc exp run -S": "a fragment in the prose (the commands above)",
    "make claim": OTHER_PROFILE,
    "make full": OTHER_PROFILE,
    "make test": "this suite",
    "make test-all": "this suite",
    "make lint": "ruff (CI runs it)",
    "make bench": "timings of this machine, no pipeline output (minutes)",
    "make screenshot": "headless Chromium and the default profile's demo",
    "make readme": "rewrites README.md's tables from reports/out (tests/test_readme.py checks them)",
    "make paper-check": "the paper's 63 cases (../shared) on the default profile's networks, minutes; "
                        "tests/test_report.py checks its report",
    "make ppn-edge-study": "collects, trains and evaluates a second push network (about 20 min); "
                           "tests/test_ppn_edge.py and tests/test_report.py check its parts",
    "make novel-check": "22 novel cases x 3 planners x 3 perceptions, and MCTS-50 on them at 5 trials, on the "
                        "default profile's networks (about 110 min); "
                        "tests/test_report.py checks its report",
}


def readme_commands() -> list[str]:
    """README.md's commands: every line of its code blocks (comments off), and the prose's quoted
    `python -m ...`, `dvc ...` and `make ...`."""
    text = (ROOT / "README.md").read_text()
    block = re.compile(r"^```[^\n]*\n(.*?)^```", re.S | re.M)
    found = [re.split(r"\s+#", line)[0].strip() for b in block.findall(text) for line in b.splitlines()]
    found += [c for c in re.findall(r"`([^`\n]+)`", block.sub("", text)) if c.startswith(("python ", "dvc ", "make "))]
    return list(dict.fromkeys(c for c in found if c))


def test_every_readme_command_is_run_by_the_tiny_test_or_skipped_for_a_reason():
    commands = set(readme_commands())
    assert not set(README_RUN) & set(README_SKIP)
    assert commands == set(README_RUN) | set(README_SKIP), (
        f"new in README.md: {sorted(commands - set(README_RUN) - set(README_SKIP))}; "
        f"gone from it: {sorted((set(README_RUN) | set(README_SKIP)) - commands)}")


@pytest.mark.e2e
def test_every_readme_command_runs_on_the_tiny_profile_and_leaves_dvc_status_clean(tiny, tmp_path):
    """After the tiny pipeline: each README command (hand runs into runs/manual/, the live ones streaming
    to a headless rerun server) succeeds, and `dvc status` stays clean: no hand run writes into a stage's
    outputs or dependencies, and none meets a stage's resume log. A hand run of a stage's row, with the
    profile named, plays that stage's settings and episodes."""
    received = tmp_path / "live.rrd"
    with headless_server(rerun_executable(), received) as port:
        for readme, cmd in README_RUN.items():
            if cmd is not None:
                r = tiny.run(cmd.format(live=live_url(port)), timeout=900)
                assert r.returncode == 0, f"`{readme}` as `{cmd}`:\n{(r.stdout + r.stderr)[-3000:]}"
        for _ in range(100):  # what the server got is on disk while it runs
            if received.is_file() and received.stat().st_size > 0:
                break
            time.sleep(0.1)
    assert received.is_file() and received.stat().st_size > 0, "the live runs streamed nothing"
    status = tiny.dvc("status")
    assert status.returncode == 0 and "up to date" in status.stdout, status.stdout
    runs = tiny.project / "runs"
    manual = runs / "manual"
    assert (manual / "evaluate" / "hard" / "more-10" / "episodes.csv").is_file()
    assert (manual / "demo" / "more" / "episode-000.rrd").is_file() and list((manual / "live").glob("*.rrd"))
    # the README's tiny PPN command is the tiny pipeline's evaluate_ppn@simple: the same stamp, the same play
    hand, stage = manual / "evaluate" / "simple" / "ppn-0", runs / "evaluate" / "simple" / "ppn-0"
    assert read_header(hand / "episodes.jsonl")["stamp"] == read_header(stage / "episodes.jsonl")["stamp"]
    pd.testing.assert_frame_equal(pd.read_csv(hand / "episodes.csv").drop(columns=TIME),
                                  pd.read_csv(stage / "episodes.csv").drop(columns=TIME))


def undeclared(project: Path) -> list[str]:
    """Files under ``runs/`` that no stage of the project declares as an output, a metric or a plot
    (Hydra's run folders, the generated-suite cache ``runs/cases`` and hand runs' ``runs/manual`` aside)."""
    from dvc.repo import Repo  # noqa: PLC0415

    with Repo(str(project)) as repo:
        declared = [project / str(o.def_path) for s in repo.index.stages for o in s.outs]
    return sorted(str(f.relative_to(project)) for f in (project / "runs").rglob("*")
                  if f.is_file() and ".hydra-run" not in f.parts
                  and f.parts[len(project.parts) + 1] not in ("cases", "manual")
                  and not any(f == d or d in f.parents for d in declared))


# The claims' verdicts (reports/tables.py: must_reach, real_checks; "met" in REPORT.md's claim tables):
# parsed from the report and judged again here, from the runs' episodes.csv and perception.csv, by
# the rule each claim states. Claims judged elsewhere (the paired comparisons: tests/test_report.py)
# are left to those tests.
YES, NO = "yes", "**no**"


def claim_verdicts(report: str) -> dict[str, str]:
    """Every row of the report's claim tables (a header ``| target ... | met | ours |``): claim -> met."""
    out: dict[str, str] = {}
    in_table = False
    for line in report.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else None
        if cells is None:
            in_table = False
        elif len(cells) == 3 and cells[1] == "met":
            in_table = True
        elif in_table and not set(cells[0]) <= set("-: "):
            assert cells[0] not in out, f"claim {cells[0]!r} judged twice"
            out[cells[0]] = cells[1]
    return out


def _case_seconds(episodes: pd.DataFrame) -> float:
    """A run's time: the mean over cases of the mean seconds of a case's trials."""
    return float(episodes.groupby("case")["total_s"].mean().mean())


def expected_verdicts(runs: Path, suite: str = "hard") -> dict[str, str]:
    """The verdict each claim must get, judged from the files under ``runs`` (``evaluate/<suite>/<planner>-
    <budget>/episodes.csv``, ``real_eval/more-10/``): completion claims (every trial of the run
    completed), time claims (ratios of mean seconds per case), the PPN fastest of the suite's runs, and
    the robot stage's median pose errors."""
    def verdict(met: bool) -> str:
        return YES if met else NO

    found = {f.parent.name: pd.read_csv(f) for f in sorted((runs / "evaluate" / suite).glob("*-*/episodes.csv"))}
    label = {name: "PPN" if name.startswith("ppn-") else name.upper() for name in found}
    out = {}
    for name, episodes in found.items():
        if name in ("more-10", "more-50"):
            out[f"{label[name]} completes every case (100 %)"] = verdict(bool((episodes["completed"] == 1).all()))
    for name, most in (("more-10", 0.3), ("more-50", 0.5)):
        if name in found and "mcts-50" in found:
            ratio = _case_seconds(found[name]) / _case_seconds(found["mcts-50"])
            out[f"{label[name]} time <= {most} x MCTS-50"] = verdict(ratio <= most)
    ppn = [n for n in found if n.startswith("ppn-")]
    if ppn:
        times = {n: _case_seconds(e) for n, e in found.items()}
        out["PPN fastest"] = verdict(min(times, key=times.__getitem__) == ppn[0])
    real = runs / "real_eval" / "more-10"
    if (real / "episodes.csv").is_file():
        out["MORE-10 completes all cases"] = verdict(bool((pd.read_csv(real / "episodes.csv")["completed"] == 1).all()))
    frames = [pd.read_csv(f) for f in sorted((runs / "real_eval").glob("*/perception.csv"))]
    if frames:
        rows = pd.concat(frames)
        matched = rows[(rows["object"] >= 0) & rows["position_error_mm"].notna()]
        met = matched["position_error_mm"].median() <= 5 and matched["yaw_error_deg"].dropna().median() <= 5
        out["pose error median <= 5 mm / 5 deg"] = verdict(bool(met))
    return out


def check_verdicts(report: str, runs: Path) -> dict[str, str]:
    """Assert that every claim ``expected_verdicts`` judges is in the report with that verdict, and that
    no claim of the report is left unjudged (``-``) while its runs are there; returns the verdicts."""
    got, want = claim_verdicts(report), expected_verdicts(runs)
    wrong = {claim: (got.get(claim, "<missing>"), verdict) for claim, verdict in want.items()
             if got.get(claim) != verdict}
    assert not wrong, f"claim: (the report's verdict, the runs') {wrong}"
    assert all(v in (YES, NO, "-") for v in got.values()), got
    return got


def _planted_runs(root: Path, solved: bool) -> Path:
    """Runs whose verdicts are known: with ``solved``, every planner completes every trial, the PPN is
    the fastest, MORE-10 takes 0.2 x MCTS-50's time and perception errs 2 mm / 1 deg; otherwise MORE-10
    fails case B (in simulation and on the robot stage), takes 0.6 x MCTS-50's time, the PPN is the
    slowest and perception errs 7 mm."""
    def write(folder: Path, planner: str, budget: int, rows: list[tuple[str, int, float]]) -> None:
        folder.mkdir(parents=True)
        pd.DataFrame([dict(case=case, trial=0, seed=0, planner=planner, budget=budget, completed=done,
                           num_actions=3 if done else 5, num_pushes=2 if done else 5, grasp_attempts=1 if done else 0,
                           grasp_successes=done, plan_s=0.9 * secs, exec_s=0.1 * secs, total_s=secs)
                      for case, done, secs in rows]).to_csv(folder / "episodes.csv", index=False)

    hard = root / "evaluate" / "hard"
    write(hard / "mcts-50", "mcts", 50, [("A", 1, 10.0), ("B", 1, 10.0)])
    write(hard / "more-10", "more", 10, [("A", 1, 2.0), ("B", int(solved), 2.0 if solved else 10.0)])
    write(hard / "more-50", "more", 50, [("A", 1, 4.0), ("B", 1, 4.0)])
    write(hard / "ppn-0", "ppn", 0, [("A", 1, 0.5 if solved else 20.0), ("B", 1, 0.5 if solved else 20.0)])
    (root / "evaluate" / "simple").mkdir()
    write(root / "real_eval" / "more-10", "more", 10, [("A", 1, 2.0), ("B", int(solved), 2.0)])
    error = 2.0 if solved else 7.0
    pd.DataFrame([dict(case=c, trial=0, seed=0, step=s, object=k, shape_true="cube", shape_est="cube",
                       position_error_mm=error, yaw_error_deg=1.0, fit=1.0, detected=2, on_table=2)
                  for c in "AB" for s in range(2) for k in range(2)]).to_csv(
        root / "real_eval" / "more-10" / "perception.csv", index=False)
    return root


@pytest.mark.parametrize("solved", [True, False])
def test_claim_verdicts_are_parsed_from_the_report_and_judged_again(tmp_path, solved):
    """The report of planted runs: each claim's verdict as the planted numbers make it, and the same as
    ``check_verdicts`` (what the tiny pipeline test applies to its report) judges from the runs."""
    from reports.build import build  # noqa: PLC0415

    runs = _planted_runs(tmp_path / "runs", solved)
    none = tmp_path / "none"
    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        cfg = compose("report", overrides=[f"evaluate={runs / 'evaluate'}", f"real_eval={runs / 'real_eval'}",
                                           f"out={tmp_path / 'out'}", f"ablation={none}.csv", f"ablate={none}",
                                           f"ppn={none}", f"push_data={none}", f"params={none}.yaml",
                                           f"lifelong={none}.csv"])
    report = build(cfg).read_text()
    verdict = YES if solved else NO
    planted = {"MORE-10 completes every case (100 %)": verdict, "MORE-50 completes every case (100 %)": YES,
               "MORE-10 time <= 0.3 x MCTS-50": verdict, "MORE-50 time <= 0.5 x MCTS-50": YES,
               "PPN fastest": verdict, "MORE-10 completes all cases": verdict,
               "pose error median <= 5 mm / 5 deg": verdict}
    judged = check_verdicts(report, runs)
    assert {claim: judged.get(claim) for claim in planted} == planted
    assert expected_verdicts(runs) == planted
