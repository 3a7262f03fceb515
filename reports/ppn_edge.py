"""Issue 28's PPN study (``make ppn-edge-study``): the pipeline's push network against one trained on
the pipeline's data plus edge-target episodes (``tools/edge_arrangements.py``), each evaluated with
the report's settings: the PPN alone on the generated hard and simple suites and the paper's 63
train cases, MORE-10 on the hard suite. Writes ``<out>/REPORT.md``:

    python -m reports.ppn_edge runs/manual/ppn_edge reports/ppn_edge

The pipeline's runs are ``runs/evaluate/<suite>/<run>`` and ``make paper-check``'s
``runs/manual/paper_train/ppn-0``; the study's ``<study>/eval/<suite>/<run>``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pandas as pd

from more.evaluation.metrics import unsolved_cases
from more.evaluation.results import parse_run
from more.infra.atomic import write_text
from reports.tables import _num, results_table, to_markdown

RUNS = (("hard", "ppn-0"), ("simple", "ppn-0"), ("paper_train", "ppn-0"), ("hard", "more-10"))
"""(suite, run) pairs compared."""


def pipeline_run(suite: str, run: str) -> Path:
    """Where the pipeline (or ``make paper-check``) keeps its run of ``suite``."""
    return Path("runs/manual/paper_train" if suite == "paper_train" else f"runs/evaluate/{suite}") / run


def rows(study: Path) -> list[dict]:
    """One row per (suite, run, network) with both runs present."""
    out = []
    for suite, name in RUNS:
        pair = (("pipeline", pipeline_run(suite, name)), ("+ edge data", study / "eval" / suite / name))
        for network, folder in pair:
            run = parse_run(folder)
            if run is None:
                continue
            r = next(results_table([run], {}).itertuples())
            bad = ", ".join(unsolved_cases(run.episodes())) or "none"
            out.append({"suite": suite, "method": r.method, "network": network,
                        "actions": _num(r.actions, "{:.2f}"), "counted actions": _num(r.counted, "{:.2f}"),
                        "completion": _num(r.completion, "{:.1%}"), "unsolved": bad,
                        "cases x trials": f"{int(r.cases)} x {int(r.trials)}"})
    return out


def main(study: str, out: str) -> None:
    folder = Path(study)
    held = ""
    nets = (("pipeline", Path("runs/train_ppn/stage2")), ("+ edge data", folder / "stage2"))
    for name, net in nets:
        f = net / "metrics.json"
        if f.is_file():
            m = json.loads(f.read_text())
            held += (f"- {name}: held-out trees' top-1 {m['val_top1']:.3f} (random {m['random_top1']:.3f}) over "
                     f"{m['val_roots']} roots, {m['train_records']} training records\n")
    text = ("# The PPN with edge-target data (issue 28)\n\n"
            f"`make ppn-edge-study`: runs in `{folder}`; every other setting the report's.\n\n"
            + to_markdown(pd.DataFrame(rows(folder))) + "\n\n" + held
            + "\nThe held-out trees are every 4th arrangement of each network's own data, so the two top-1 "
              "figures are of other trees.\n")
    Path(out).mkdir(parents=True, exist_ok=True)
    write_text(Path(out) / "REPORT.md", text)
    print(text)


if __name__ == "__main__":
    main(*sys.argv[1:3])
