"""The package layout is the architecture: each package of ``more`` is a layer and imports only the
layers below it (``more.LAYERS`` is the map, the only one). Checked on the source, so an import that breaks
the rule fails here, whatever runs it; the checker is shown to catch one on a planted module."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

from more import LAYERS

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "more"

BELOW = {layer: below for layer, (below, _) in LAYERS.items()}
"""Layer -> the layers it may import (its own is always allowed)."""
FACADES = {"more.cases": "world", "more.bench": "evaluation"}
"""Top-level modules kept for the docs/DESIGN.md §4 contracts, and the layer each stands in for."""
FOREIGN = {"hydra", "omegaconf", "pipelines", "reports", "tests"}
"""Never imported by the library: configuration is composed by the entry points."""
NO_SIMULATOR = {"search": {"pybullet", "torch"}, "infra": {"pybullet", "torch"}, "world": {"torch"}}
"""Third-party modules a layer must not need (the search never sees the simulator, mctx's rule)."""


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> str | None:
    if module in FACADES:
        return FACADES[module]
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "more" and parts[1] in BELOW else None


def runtime_imports(source: str, module: str, typing: bool = False) -> list[tuple[int, str]]:
    """``(line, module)`` of every import that runs (``if TYPE_CHECKING:`` blocks left out unless
    ``typing``), relative imports resolved against ``module``."""
    tree = ast.parse(source)
    typing_only = set()
    for node in ast.walk(tree):
        if not typing and isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            typing_only.update(id(n) for stmt in node.body for n in ast.walk(stmt))
    found = []
    for node in ast.walk(tree):
        if id(node) in typing_only:
            continue
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(module.split(".")[: -node.level] + ([base] if base else []))
            found.append((node.lineno, base))
            found += [(node.lineno, f"{base}.{a.name}") for a in node.names]  # submodules imported by name
    return found


def violations(files: dict[str, str]) -> list[str]:
    """Every import in ``files`` (module name -> source) that breaks the layering."""
    out = []
    for module, source in sorted(files.items()):
        layer = layer_of(module)
        seen = set()
        for line, target in runtime_imports(source, module):
            if line in seen:  # ``from a import b`` also lists ``a.b``: one finding per statement
                continue
            top = target.split(".")[0]
            other = layer_of(target)
            if top in FOREIGN:
                found = f"imports {target} (the library never imports {top})"
            elif layer in NO_SIMULATOR and top in NO_SIMULATOR[layer]:
                found = f"imports {target}: the {layer} layer must not need {top}"
            elif layer is not None and other is not None and other != layer and other not in BELOW[layer]:
                found = (f"imports {target}: layer {layer} may import only "
                         f"{sorted(BELOW[layer]) or 'nothing of the project'}, not {other}")
            else:
                continue
            seen.add(line)
            out.append(f"{module}:{line} {found}")
    return out


def project_sources() -> dict[str, str]:
    return {module_name(p): p.read_text() for p in sorted(PACKAGE.rglob("*.py"))}


def test_the_map_is_bottom_up():
    """A layer may import only layers listed before it in ``more.LAYERS``."""
    seen: set[str] = set()
    for layer, (below, what) in LAYERS.items():
        assert below <= seen, f"{layer} may import {sorted(below - seen)}, listed after it"
        assert what, f"{layer} says what it holds"
        seen.add(layer)


def test_every_package_is_a_known_layer():
    packages = {p.name for p in PACKAGE.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert packages == set(BELOW)
    flat = {p.stem for p in PACKAGE.glob("*.py")} - {"__init__"}
    assert {f"more.{m}" for m in flat} == set(FACADES), "top-level modules are only the contract facades"


def test_no_lower_layer_imports_a_higher_one():
    assert violations(project_sources()) == []


def test_no_import_cycle_between_modules():
    """Typing-only imports included: a circle of them is still two modules that need each other."""
    files = project_sources()
    graph = {m: {t for _, t in runtime_imports(s, m, typing=True) if t in files and t != m} for m, s in files.items()}
    # a package's __init__ re-exporting its modules is not a cycle of the layout
    graph = {m: {t for t in ts if not m.startswith(t + ".")} for m, ts in graph.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for t in sorted(graph[m]):
            if state.get(t) == 1:
                cycles.append(" -> ".join(path[path.index(t):] + [t]) if t in path else f"{m} -> {t}")
            elif t not in state:
                visit(t, path + [t])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert cycles == []


@pytest.mark.parametrize("planted, expected", [
    ("from more.planning.model import PlanningModel\n", "layer world may import only ['infra'], not planning"),
    ("import more.evaluation.trials\n", "not evaluation"),
    ("from hydra.utils import instantiate\n", "never imports hydra"),
    ("import torch\n", "must not need torch"),
])
def test_the_check_catches_an_upward_import(planted, expected):
    files = project_sources()
    files["more.world.planted"] = planted
    found = violations(files)
    assert len(found) == 1 and expected in found[0] and found[0].startswith("more.world.planted:1 ")


def test_imports_under_type_checking_do_not_count():
    source = "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from more.evaluation.trials import evaluate\n"
    assert violations({"more.world.planted": source}) == []


MAX_LINES = 400
MAX_PARAMETERS = 6  # more.evaluation: a run's settings travel as one value (TrialSetup, TrialPlan, RunLog, Fanout)


def parameters(source: str) -> list[tuple[str, int]]:
    """``(function, parameter count)`` of every function in ``source``, ``self`` / ``cls`` left out."""
    out = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            a = node.args
            names = [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs] + [p.arg for p in (a.vararg, a.kwarg) if p]
            out.append((node.name, len([n for n in names if n not in ("self", "cls")])))
    return out


def test_modules_stay_small_and_evaluation_signatures_short():
    files = project_sources()
    long = {m: s.count("\n") for m, s in files.items() if s.count("\n") > MAX_LINES}
    assert long == {}, f"modules over {MAX_LINES} lines: split them by concern"
    wide = [(m, f, n) for m, s in files.items() if m.startswith("more.evaluation") for f, n in parameters(s)
            if n > MAX_PARAMETERS]
    assert wide == [], f"functions of more.evaluation with more than {MAX_PARAMETERS} parameters"
    assert parameters("def f(self, a, b=1, *c, d, **e): ...") == [("f", 5)], "the count itself"
