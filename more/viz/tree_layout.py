"""Search trees as node-link diagrams: the layout (leaves in depth-first order, parents centred above
their children, columns by depth) and its drawing in rerun's 2-D space (``draw_tree``)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from more.viz.drawing import CHOSEN_COLOR, NODE_COLOR, PUSH_COLOR, ROOT_COLOR, rc_to_xy


@dataclass
class TreeNode:
    """One search-tree node as :meth:`Recorder.log_tree_nodes` reads it (a dict with these keys or any
    object with these attributes works as well; missing fields take these defaults).

    Attributes:
        id: unique, hashable.
        parent: the parent's id; None (or an id not in the list) for a root.
        depth: tree depth; None = computed from the parent links (root 0).
        visits: visit count N.
        value: value estimate Q (drawn as given).
        reward: immediate reward of the action into this node, or None.
        action: ``(start_rc, end_rc)`` push in pixels (row, col) that led here, or None.
        chosen: on the chosen path (highlighted).
        prior: the search prior of that action (MORE's PPN value), or None (not drawn).
    """

    id: Any
    parent: Any = None
    depth: int | None = None
    visits: int = 0
    value: float | None = None
    reward: float | None = None
    action: tuple[Sequence[float], Sequence[float]] | None = None
    chosen: bool = False
    prior: float | None = None


_NODE_FIELDS = ("id", "parent", "depth", "visits", "value", "reward", "action", "chosen", "prior")


def _as_tree_node(node: Any) -> TreeNode:
    if isinstance(node, TreeNode):
        return node
    if isinstance(node, Mapping):
        get = node.get
    else:

        def get(name: str, default: Any = None) -> Any:
            return getattr(node, name, default)

    defaults = TreeNode(id=None)
    values = {f: get(f, getattr(defaults, f)) for f in _NODE_FIELDS}
    if values["id"] is None:
        raise ValueError(f"tree node without an id: {node!r}")
    return TreeNode(**values)


@dataclass(frozen=True)
class TreeLayout:
    """Node-link layout of a forest: ``xy[i]`` is node ``i``'s position (x = depth, y = leaf order),
    ``parent_index[i]`` its parent's index or -1, ``depth[i]`` the structural depth (root 0)."""

    nodes: list[TreeNode]
    xy: np.ndarray
    parent_index: np.ndarray
    depth: np.ndarray


def layout_tree(nodes: Iterable[Any], x_gap: float = 100.0, y_gap: float = 20.0) -> TreeLayout:
    """Lay out a forest: leaves at consecutive rows in depth-first order (children in list order),
    each parent at the mean row of its children, columns by depth (``node.depth`` when given).

    Raises ValueError on duplicate ids. Nodes caught in a parent cycle are placed as extra roots.
    """
    tree = [_as_tree_node(n) for n in nodes]
    index: dict[Any, int] = {}
    for i, n in enumerate(tree):
        if n.id in index:
            raise ValueError(f"duplicate tree node id {n.id!r}")
        index[n.id] = i
    count = len(tree)
    parent = np.full(count, -1, dtype=np.int64)
    children: list[list[int]] = [[] for _ in range(count)]
    roots = []
    for i, n in enumerate(tree):
        p = index.get(n.parent, -1) if n.parent is not None else -1
        if p < 0 or p == i:
            roots.append(i)
        else:
            parent[i] = p
            children[p].append(i)

    row = np.full(count, np.nan)
    depth = np.full(count, -1, dtype=np.int64)
    next_leaf = 0

    def place(root: int) -> None:
        nonlocal next_leaf
        depth[root] = 0
        stack = [(root, False)]
        while stack:
            i, done = stack.pop()
            if done:
                row[i] = float(np.mean(row[children[i]]))
                continue
            if not children[i]:
                row[i] = next_leaf
                next_leaf += 1
                continue
            stack.append((i, True))
            for c in reversed(children[i]):
                depth[c] = depth[i] + 1
                stack.append((c, False))

    for r in roots:
        place(r)
    for i in range(count):  # parent cycles: unreachable from any root; cut the cycle at i
        if depth[i] < 0:
            children[parent[i]].remove(i)
            parent[i] = -1
            place(i)

    col = np.array([n.depth if n.depth is not None else depth[i] for i, n in enumerate(tree)], dtype=float)
    xy = np.stack([col * x_gap, row * y_gap], axis=-1).astype(np.float32) if count else np.zeros((0, 2))
    return TreeLayout(nodes=tree, xy=xy, parent_index=parent, depth=depth)


def _fmt(value: float | None) -> str:
    return "-" if value is None else f"{float(value):.3g}"


def node_stats(node: TreeNode) -> str:
    """``N= Q=``, plus ``P=`` (the prior) when the node carries one."""
    text = f"N={int(node.visits or 0)} Q={_fmt(node.value)}"
    return text if node.prior is None else f"{text} P={_fmt(node.prior)}"


def draw_tree(rr: Any, rec: Any, lay: TreeLayout, path: str, image: Any, actions: str,
              show_labels: bool | None) -> None:
    """``Recorder.log_tree_nodes``'s drawing, at the stream's current time: ``rr`` the rerun module,
    ``rec`` its recording stream, ``image`` the state's encoded colour image or None."""
    tree_path, state_path = f"{path}/tree", f"{path}/state"
    count = len(lay.nodes)
    if count == 0:
        rec.log(tree_path, rr.Clear(recursive=True))
        rec.log(f"{state_path}/actions", rr.Clear(recursive=True))
        return

    visits = np.array([max(int(n.visits or 0), 0) for n in lay.nodes], dtype=float)
    chosen = np.array([bool(n.chosen) for n in lay.nodes])
    is_root = lay.parent_index < 0
    max_visits = max(visits.max(), 1.0)

    # links
    link_children = np.flatnonzero(~is_root)
    if link_children.size:
        strips = [np.stack([lay.xy[lay.parent_index[c]], lay.xy[c]]) for c in link_children]
        on_path = chosen[link_children] & chosen[lay.parent_index[link_children]]
        rec.log(
            f"{tree_path}/links",
            rr.LineStrips2D(
                strips,
                colors=[CHOSEN_COLOR if p else (120, 120, 120) for p in on_path],
                radii=[1.5 if p else 0.5 for p in on_path],
                draw_order=1.0,
            ),
        )
    else:
        rec.log(f"{tree_path}/links", rr.Clear(recursive=False))

    # nodes
    colors = [
        CHOSEN_COLOR if c else (ROOT_COLOR if r else NODE_COLOR)
        for c, r in zip(chosen, is_root, strict=True)
    ]
    radii = 2.0 + 4.0 * np.sqrt(visits / max_visits)
    labels = [f"{n.id} {node_stats(n)}" for n in lay.nodes]
    rec.log(
        f"{tree_path}/nodes",
        rr.Points2D(
            lay.xy, radii=radii, colors=colors, labels=labels, show_labels=show_labels, draw_order=2.0
        ),
    )

    # state image and its expanded actions
    if image is not None:
        rec.log(f"{state_path}/color", image)
    picked = [
        i
        for i, n in enumerate(lay.nodes)
        if n.action is not None and (actions == "all" or (lay.depth[i] == 1))
    ]
    if picked:
        starts = np.stack([rc_to_xy(lay.nodes[i].action[0]) for i in picked])
        ends = np.stack([rc_to_xy(lay.nodes[i].action[1]) for i in picked])
        arrow_colors = []
        for i in picked:
            if chosen[i]:
                arrow_colors.append((*CHOSEN_COLOR, 255))
            else:
                alpha = int(70 + 185 * visits[i] / max_visits)
                arrow_colors.append((*PUSH_COLOR, alpha))
        rec.log(
            f"{state_path}/actions",
            rr.Arrows2D(
                origins=starts,
                vectors=ends - starts,
                colors=arrow_colors,
                radii=[1.5 if chosen[i] else 0.8 for i in picked],
                labels=[node_stats(lay.nodes[i]) for i in picked],
                show_labels=show_labels,
                draw_order=10.0,
            ),
        )
    else:
        rec.log(f"{state_path}/actions", rr.Clear(recursive=False))
