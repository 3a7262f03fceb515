"""Perception accuracy on a case suite: lay out each case in the simulated reality, perceive it once,
score the estimate against the hidden truth.

    python -m more.robot.check --cases ../shared/paper-cases/train [--limit N] [--seed S] [--none] [--out CSV]

Prints the medians of ``more.robot.scene.perception_summary``; ``--out`` keeps the rows.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import pandas as pd
from tqdm import tqdm

from more.infra.atomic import write_csv
from more.robot.perception import PerceptionConfig, perceive
from more.robot.scene import PERCEPTION_COLUMNS, perception_summary, score
from more.robot.sim_real import Perturbation, SimRealRobot
from more.world.cases import Case, load_dir


def check_perception(cases: Sequence[Case], robot: SimRealRobot, perception: PerceptionConfig | None = None,
                     seed: int = 0) -> list[dict]:
    """One frame per case (perturbations drawn from ``seed`` + the case index); perception rows."""
    rows: list[dict] = []
    for k, case in enumerate(tqdm(cases, desc="perceive", unit="case", dynamic_ncols=True)):
        robot.reset(case, seed + k)
        found = perceive(robot.observe(), perception or PerceptionConfig())
        rows += [dict(case=case.name, trial=0, seed=seed + k, **r) for r in score(found, robot.hidden_truth(), 0)]
    return rows


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", required=True, help="a folder of case files")
    parser.add_argument("--limit", type=int, default=0, help="only the first N cases (0: all)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--none", action="store_true", help="no perturbation: model-exact reality, noiseless camera")
    parser.add_argument("--out", help="write the perception rows to this CSV")
    args = parser.parse_args(argv)
    cases = load_dir(args.cases)
    cases = cases[:args.limit] if args.limit else cases
    with SimRealRobot(perturbation=Perturbation.none() if args.none else Perturbation()) as robot:
        rows = check_perception(cases, robot, seed=args.seed)
    if args.out:
        write_csv(Path(args.out), pd.DataFrame(rows, columns=PERCEPTION_COLUMNS))
    print(json.dumps(perception_summary(rows), indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
