"""One guided search tree: a MORE search from a case's start state, drawn level by level. Each node
shows N (visits), Q (best return) and P (the PPN prior of the push that led to it); unexpanded
candidates are left out; the chosen branch is red."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from more.planning.model import PlanningModel
from more.planning.planners import TreePlanner
from more.search.types import Node
from more.world.cases import Case
from more.world.world import World
from reports.plotting import plt, save


def search_tree(case: Case, planner: TreePlanner, grasp, seed: int = 0) -> tuple[Node, tuple]:
    """The root of ``planner``'s first search on ``case`` and the chosen branch's actions."""
    rng = np.random.default_rng(seed)
    with World() as world:
        world.load(case)
        model = PlanningModel(world, grasp, rng)
        result = planner.plan(model, world.snapshot(), rng, world.observe())
    return result.root, result.path


def draw(root: Node, path: tuple, out: Path, title: str) -> Path:
    levels: dict[int, list[Node]] = {}
    for node in root.iter_nodes():
        levels.setdefault(node.depth, []).append(node)
    chosen = {id(root)}
    node = root
    for action in path:
        node = node.children[action]
        chosen.add(id(node))
    pos: dict[int, tuple[float, float]] = {}
    for depth, nodes in levels.items():
        for k, n in enumerate(nodes):
            pos[id(n)] = ((k + 0.5) / len(nodes), -depth)
    width = max(len(v) for v in levels.values())
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * width), 1.6 + 1.6 * len(levels)))
    for n in root.iter_nodes():
        x, y = pos[id(n)]
        for c in n.children.values():
            cx, cy = pos[id(c)]
            on = id(c) in chosen
            ax.plot([x, cx], [y, cy], color="tab:red" if on else "0.6", lw=2 if on else 1, zorder=1)
        text = f"N={n.visits}\nQ={n.best_return:.2f}" + ("" if n.parent is None else f"\nP={n.prior:.2f}")
        if n.step.graspable:
            text += "\ngraspable"
        ax.text(x, y, text, ha="center", va="center", fontsize=7, zorder=2,
                bbox=dict(boxstyle="round", fc="mistyrose" if id(n) in chosen else "white",
                          ec="tab:red" if id(n) in chosen else "0.5"))
    ax.set_ylim(-(len(levels) - 0.5), 0.5)
    ax.set_xlim(-0.02, 1.02)
    ax.set_yticks([-d for d in levels], [f"depth {d}" for d in levels])
    ax.set_xticks([])
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return save(fig, out)
