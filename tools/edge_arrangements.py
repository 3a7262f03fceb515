"""The edge-target training arrangements of issue 28's PPN study (``make ppn-edge-study``).

Every PPN failure on the generated hard suite is a case whose target lies by the table's edge (the
odd ones), and the pipeline's PPN learns from few such episodes: the training suite's odd
arrangements have their target by the edge, but its target switches 1-4 move the target away from
it. This writes the odd arrangements ``train-031``, ``train-033``, ... of
``more.world.suites.training_suite`` beyond the pipeline's first ``skip`` (so none is one the
pipeline collected) as case files, for ``collect_push cases=dir``.

    python tools/edge_arrangements.py runs/manual/edge_arr [n] [skip]
"""

from __future__ import annotations

import sys
from pathlib import Path

from more.world.cases import save
from more.world.suites import training_suite


def write_edge_arrangements(out: Path, n: int = 30, skip: int = 30) -> list[str]:
    """Write ``n`` odd arrangements after the first ``skip`` into ``out``; returns their names."""
    out.mkdir(parents=True, exist_ok=True)
    cases = training_suite(seed=1, n_cases=skip + 2 * n)  # conf/cases/train_generated.yaml's seed
    edge = [c for i, c in enumerate(cases) if i >= skip and i % 2]
    for case in edge:
        save(case, out / f"{case.name}.txt")
    return [c.name for c in edge]


if __name__ == "__main__":
    args = sys.argv[1:]
    names = write_edge_arrangements(Path(args[0]), *(int(a) for a in args[1:3]))
    print(f"{len(names)} edge-target arrangements ({names[0]} ... {names[-1]}) -> {args[0]}")
