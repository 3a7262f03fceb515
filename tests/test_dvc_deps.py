"""Every DVC stage lists what its command runs. For each stage of ``dvc.yaml`` (as DVC resolves it),
the project modules its ``python -m`` command imports, transitively (lazy imports inside functions
included), the modules its composed config instantiates (``_target_``) and the config files Hydra
composes for it (the primary config and every group choice) must each be covered by one of the
stage's deps: the file itself or a folder above it. Otherwise a change there would leave the stage
"up to date" when it is not.

The profile is the exception. Every entry point's config includes it (``- profile: default``) for its
defaults, but its files (``conf/profile/``, and the groups its own defaults list selects:
``conf/evaluators/``, ``conf/ppn_model/``, ``conf/episode/``) are what ``params.yaml`` holds: a stage
gets those values as overrides on its command and tracks them as ``params``, and
tests/test_pipeline.py checks that no stage's config takes anything from the profile its command
does not pass. So they are no file deps (an edit of one profile would rerun every stage), and the
profile's sections a stage carries unchanged add no ``_target_`` of theirs."""

from __future__ import annotations

import ast
import shlex
from functools import cache
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
PROJECT = ("more", "pipelines", "reports")


def module_file(name: str) -> Path | None:
    """The project file that defines module ``name`` (a package's ``__init__.py``), or None."""
    parts = name.split(".")
    if parts[0] not in PROJECT:
        return None
    base = ROOT.joinpath(*parts)
    for candidate in (base.with_suffix(".py"), base / "__init__.py"):
        if candidate.is_file():
            return candidate
    return None


def with_packages(name: str) -> list[Path]:
    """Importing ``a.b.c`` runs ``a/__init__``, ``a/b/__init__`` and ``a/b/c``: their files."""
    parts = name.split(".")
    files = [module_file(".".join(parts[:k])) for k in range(1, len(parts) + 1)]
    return [f for f in files if f is not None]


def imported(path: Path) -> set[str]:
    """Modules ``path`` imports when it runs (``if TYPE_CHECKING:`` blocks left out)."""
    tree = ast.parse(path.read_text())
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    if path.name == "__init__.py":
        package += ".__init__"
    names = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(package.split(".")[: -node.level] + ([base] if base else []))
            names.add(base)
            names.update(f"{base}.{a.name}" for a in node.names if module_file(f"{base}.{a.name}"))
    return names


@cache
def closure(module: str) -> frozenset[Path]:
    """Every project file that runs when ``module`` is imported or run."""
    seen: set[Path] = set()
    todo = [module]
    while todo:
        for f in with_packages(todo.pop()):
            if f not in seen:
                seen.add(f)
                todo.extend(imported(f))
    return frozenset(seen)


def entry_module(cmd: str) -> tuple[str, list[str]]:
    """``python -m X args...`` -> (X, the args)."""
    words = shlex.split(cmd)
    k = words.index("-m")
    return words[k + 1], words[k + 2:]


def config_name(module: str) -> str | None:
    """The ``config_name`` of the entry point's ``@hydra.main``, or None for a plain command."""
    for node in ast.walk(ast.parse(module_file(module).read_text())):
        if isinstance(node, ast.Call) and ast.unparse(node.func).endswith("hydra.main"):
            return next(ast.literal_eval(k.value) for k in node.keywords if k.arg == "config_name")
    return None


def targets(node) -> set[str]:
    """Every ``_target_`` in a composed config (plain data)."""
    if isinstance(node, dict):
        found = {node["_target_"]} if isinstance(node.get("_target_"), str) else set()
        return found.union(*(targets(v) for v in node.values()))
    if isinstance(node, list):
        return set().union(*(targets(v) for v in node))
    return set()


def _compose(name: str, overrides: list[str]):
    from hydra import compose, initialize_config_dir  # noqa: PLC0415

    with initialize_config_dir(config_dir=str(ROOT / "conf"), version_base="1.3"):
        return compose(name, overrides=overrides, return_hydra_config=True)


def _user_choices(cfg) -> dict[str, str]:
    return {g: c for g, c in cfg.hydra.runtime.choices.items()
            if c is not None and not g.startswith("hydra") and g.split("/")[0] != "hydra"}


@cache
def profile_groups() -> frozenset[str]:
    """The config groups of the profile's defaults tree: ``profile`` and what it selects (the choices of
    ``conf/pipeline.yaml``'s composition, the one ``params.yaml`` is)."""
    return frozenset(_user_choices(_compose("pipeline", [])))


@cache
def params() -> dict:
    return yaml.safe_load((ROOT / "params.yaml").read_text())


def composed(module: str, args: list[str]) -> tuple[set[Path], set[str]]:
    """(config files Hydra composes for the command, modules its config instantiates), the profile's
    files and the profile's sections it carries unchanged left out (the module docstring)."""
    from omegaconf import OmegaConf  # noqa: PLC0415

    name = config_name(module)
    if name is None:
        return set(), set()
    overrides = [a for a in args if "=" in a and not a.startswith("-")]
    cfg = _compose(name, overrides)
    files = {ROOT / "conf" / f"{name}.yaml"}
    for group, choice in _user_choices(cfg).items():
        if group not in profile_groups():
            files.add(ROOT / "conf" / group.split("@")[0] / f"{choice}.yaml")
    plain = OmegaConf.to_container(cfg, resolve=False)
    plain.pop("hydra", None)
    resolved = OmegaConf.to_container(OmegaConf.create(plain), resolve=True)
    carried = [k for k, v in params().items() if resolved.get(k) == v]  # the profile's, untouched
    modules = {t.rsplit(".", 1)[0] for t in targets({k: v for k, v in plain.items() if k not in carried})}
    return {f for f in files if f.is_file()}, modules


def required(cmd: str) -> set[Path]:
    """Project files and config files a stage command depends on."""
    module, args = entry_module(cmd)
    conf, instantiated = composed(module, args)
    files = set(closure(module)) | conf
    for name in instantiated:
        files |= closure(name)
    return files


def uncovered(required_files: set[Path], deps: list[str]) -> list[str]:
    """The required files that no dep (a file or a folder above it) covers, relative to the root."""
    paths = [ROOT / d for d in deps]
    return sorted(str(f.relative_to(ROOT)) for f in required_files
                  if not any(f == p or p in f.parents for p in paths))


@pytest.fixture(scope="module")
def stages() -> list[tuple[str, list[str], list[str]]]:
    """(name, commands, dep paths) of every stage, as DVC resolves ``dvc.yaml``."""
    from dvc.repo import Repo  # noqa: PLC0415

    with Repo(str(ROOT)) as repo:
        out = []
        for s in repo.index.stages:
            cmds = [s.cmd] if isinstance(s.cmd, str) else list(s.cmd)
            out.append((s.addressing, cmds, [str(d.def_path) for d in s.deps]))
    return out


def test_every_stage_lists_what_its_command_runs(stages):
    gaps = {}
    for name, cmds, deps in stages:
        missing = sorted({f for cmd in cmds for f in uncovered(required(cmd), deps)})
        if missing:
            gaps[name] = missing
    assert gaps == {}, "stages whose deps miss files their commands run:\n" + "\n".join(
        f"  {name}: {', '.join(files)}" for name, files in gaps.items())


def test_the_check_catches_a_removed_dep(stages):
    name, cmds, deps = next(s for s in stages if s[0].startswith("evaluate_more@"))
    need = required(cmds[0])
    prior = ROOT / "more" / "learning" / "ppn" / "prior.py"
    assert prior in need, "MORE's command instantiates the PPN prior (conf/planner/more.yaml)"
    covering = [d for d in deps if ROOT / d == prior or ROOT / d in prior.parents]
    assert covering and uncovered(need, deps) == []
    assert "more/learning/ppn/prior.py" in uncovered(need, [d for d in deps if d not in covering])


def test_the_derivation_follows_lazy_imports_and_config_targets():
    analytic = "grasp@grasp.execution=analytic grasp@grasp.planning=analytic"
    need = required(f"python -m pipelines.evaluate planner=more cases=hard {analytic}")
    rel = {str(f.relative_to(ROOT)) for f in need}
    assert {"more/learning/ppn/prior.py", "conf/planner/more.yaml", "conf/cases/hard.yaml",
            "conf/evaluate.yaml", "more/world/suites.py", "more/__init__.py"} <= rel
    assert "more/learning/gpn/evaluator.py" not in rel, "the analytic evaluator needs no network"
    gpn = {str(f.relative_to(ROOT)) for f in required("python -m pipelines.evaluate grasp@grasp.execution=gpn")}
    assert {"more/learning/gpn/evaluator.py", "conf/grasp/gpn.yaml"} <= gpn
    default = {str(f.relative_to(ROOT)) for f in required("python -m pipelines.evaluate")}
    assert {"more/learning/gpn/evaluator.py", "conf/grasp/gpn_checked.yaml"} <= default, "the profile's GPN"


def test_the_profile_is_params_not_a_file_dep():
    assert {"profile", "evaluators/execution", "evaluators/planning", "ppn_model", "episode"} <= profile_groups()
    files, modules = composed("pipelines.train_gpn", ["train.epochs=1"])
    rel = {str(f.relative_to(ROOT)) for f in files}
    assert rel == {"conf/train_gpn.yaml", "conf/model/gpn_fast.yaml", "conf/train/gpn.yaml"}
    assert "more.evaluation.episode" not in modules, "the profile's episode section: carried, not used"
    files, modules = composed("pipelines.evaluate", ["episode.max_actions=3"])
    assert "more.evaluation.episode" in modules and "more.learning.gpn.evaluator" in modules
