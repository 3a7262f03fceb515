"""Rebuild every table and figure from stage outputs: ``python -m reports.build [out=reports/out]``.

Writes into ``out``: ``REPORT.md`` (tables with the paper's rows next to ours, the issue's targets,
provenance, links to every figure), ``table1.md``, ``table2.md``, ``table3.md`` (once the robot
stage has runs), ``ablation.md``, ``lifelong.md`` (once the lifelong rounds ran) and the figures
``fig_actions_per_case.png``, ``fig_time_per_case.png``, ``fig_ablation.png``, ``fig_ppn_io.png``,
``fig_tree.png``, ``fig_ppn_labels.png``. Nothing is rerun except one search for the tree figure
and one PPN forward for the PPN figure.
"""

from __future__ import annotations

import json
import os
import platform
from pathlib import Path

import hydra
import pandas as pd
import torch
import yaml
from hydra.utils import instantiate
from omegaconf import DictConfig

from more.evaluation.results import find_runs
from pipelines.compose import case_suite
from reports import fig_ablation, fig_per_case, fig_ppn_io, fig_ppn_labels, fig_tree, paper
from reports.tables import (
    frame_markdown,
    lifelong_markdown,
    lifelong_table,
    markdown,
    must_reach,
    real_checks,
    real_table,
    results_table,
    table_runs,
)

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def machine() -> str:
    """This machine in one line: CPU model and cores, GPU or none, torch version."""
    cpu = platform.processor() or platform.machine()
    info = Path("/proc/cpuinfo")
    if info.is_file():
        names = [ln.split(":", 1)[1].strip() for ln in info.read_text().splitlines() if ln.startswith("model name")]
        cpu = names[0] if names else cpu
    gpu = torch.cuda.get_device_name(0) if torch.cuda.is_available() else "no GPU"
    return f"{cpu}, {os.cpu_count()} cores, {gpu}; {platform.system()} {platform.release()}; torch {torch.__version__}"


def build(cfg: DictConfig) -> Path:
    out = Path(cfg.out)
    out.mkdir(parents=True, exist_ok=True)
    for stale in [*out.glob("*.md"), *out.glob("*.png")]:  # what a build writes: no stale figure survives
        stale.unlink()
    params = yaml.safe_load(Path(cfg.params).read_text()) if Path(cfg.params).is_file() else {}
    evaluate = Path(cfg.evaluate)
    md = ["# Report: MORE reproduction\n",
          f"Rebuilt by `python -m reports.build` from the evaluation runs in `{evaluate}`. Profile "
          f"**{params.get('profile_name', '?')}** (`{cfg.params}`), seed {params.get('seed', '?')}; each row of "
          f"ours gives its cases x trials; the analytic grasp evaluator executes and plans grasps.\n",
          f"Our machine: {machine()}. The paper's: i7-9700K + RTX 2080 Ti.\n"]
    md += _table_section(cfg.table1, evaluate, paper.TABLE_I, "Table I", "hard", out, figures=True)
    md += _table_section(cfg.table2, evaluate, paper.TABLE_II, "Table II", "simple", out, figures=False)
    md += _real_section(Path(cfg.real_eval), evaluate / cfg.table1.suite, out)
    md += _targets(evaluate / cfg.table1.suite)
    md += _ablation(Path(cfg.ablation), out)
    md += _lifelong(Path(cfg.lifelong), out)
    md += _networks(cfg, out)
    report = out / "REPORT.md"
    report.write_text("\n".join(md))
    return report


def _table_section(tcfg, evaluate: Path, quoted: dict, name: str, kind: str, out: Path, figures: bool) -> list[str]:
    suite = evaluate / tcfg.suite
    runs = table_runs(suite, int(tcfg.budget))
    head = f"## {name}: {kind} cases (ours: suite `{tcfg.suite}`, `{suite}`)\n"
    if not runs:
        return [head, f"No evaluation runs in `{suite}`.\n"]
    table = results_table(runs, quoted)
    text = markdown(table)
    (out / f"table{name.split()[-1].count('I')}.md").write_text(text)
    lines = [head, text, "All runs of this suite: " + ", ".join(r.label for r in find_runs(suite)) + ".\n"]
    if figures:
        fig_per_case.draw(runs, "actions", "actions per case", f"actions per case, suite {tcfg.suite}",
                          out / "fig_actions_per_case.png")
        fig_per_case.draw(runs, "time_s", "time per case (s)", f"time per case, suite {tcfg.suite}",
                          out / "fig_time_per_case.png")
        lines += ["![actions per case](fig_actions_per_case.png)\n", "![time per case](fig_time_per_case.png)\n"]
    return lines


def _targets(suite: Path) -> list[str]:
    checks = must_reach(suite)
    lines = [f"## Targets (issue 6) on `{suite}`\n", "| target | met | ours |", "|---|---|---|"]
    for claim, met, numbers in checks:
        lines.append(f"| {claim} | {'-' if met is None else 'yes' if met else '**no**'} | {numbers} |")
    if not checks:
        lines.append("| (MCTS-50, MORE-10/50 or PPN runs missing) | - | - |")
    return lines + [""]


def _real_section(real_dir: Path, sim_suite: Path, out: Path) -> list[str]:
    head = f"## Table III: the robot stage (ours: `{real_dir}`, the simulated reality)\n"
    table = real_table(real_dir)
    if table is None:
        return [head, f"No robot-stage runs in `{real_dir}` (the `real_eval` stage).\n"]
    text = markdown(table)
    (out / "table3.md").write_text(text)
    lines = [head, "Time = planning only, as in the paper. Ours: the first cases of the hard suite through "
             "`robot=sim_real` (perturbed blocks, a miscalibrated noisy RealSense, planning on perceived poses); "
             "the paper's: 6 real cases (4 simple, 2 hard) on a UR5e.\n", text,
             "| target (issue 7) | met | ours |", "|---|---|---|"]
    for claim, met, numbers in real_checks(real_dir, sim_suite):
        lines.append(f"| {claim} | {'-' if met is None else 'yes' if met else '**no**'} | {numbers} |")
    return lines + [""]


def _ablation(path: Path, out: Path) -> list[str]:
    if not path.is_file():
        return ["## Ablation\n", f"`{path}` not found (the `ablate` stage).\n"]
    table = pd.read_csv(path)
    fig_ablation.draw(table, out / "fig_ablation.png", "ablation on the hard suite: training data x budget")
    shown = table[["method", "data_fraction", "train_records", "depth", "budget", "actions_per_case", "time_s",
                   "completion", "cases", "trials"]]
    text = frame_markdown(shown)
    (out / "ablation.md").write_text(text + "\n")
    quoted = ", ".join(f"{k} {a} actions / {t:.0f} s" for k, (a, t) in paper.ABLATION_TEXT.items())
    return ["## Ablation (paper Fig. bar-num-time)\n", text + "\n", f"Paper (22 hard cases): {quoted}.\n",
            "![ablation](fig_ablation.png)\n"]


def _lifelong(path: Path, out: Path) -> list[str]:
    head = "## Lifelong rounds (the interleaving loop)\n"
    if not path.is_file():
        return [head, f"*Placeholder:* `{path}` not found (the `lifelong@<round>` and `lifelong_rounds` stages).\n"]
    text = lifelong_markdown(lifelong_table(pd.read_csv(path)))
    (out / "lifelong.md").write_text(text)
    return [head, "Round 0: MCTS collects the training trees (`collect_push`), the PPN trains in two stages "
            "(`train_ppn`), the main evaluation gives its MORE figures on the rounds' cases. Round k: MORE with "
            "round k-1's PPN collects trees on new training arrangements, round k-1's PPN fine-tunes on every "
            "round's data, MORE with the new PPN is evaluated. Collect and train: wall seconds of the "
            "collection and of the training epochs.\n", text]


def _networks(cfg: DictConfig, out: Path) -> list[str]:
    lines = ["## Networks\n"]
    for name, folder in (("PPN stage 1", cfg.ppn_stage1), ("PPN stage 2", cfg.ppn), ("GPN", cfg.gpn),
                         ("GPN grasp check", cfg.gpn_eval)):
        path = Path(folder) / "metrics.json"
        if path.is_file():
            lines.append(f"- {name} (`{path}`): {_flat(json.loads(path.read_text()))}")
    lines.append("")
    if Path(cfg.ppn, "model.pt").is_file():
        case = case_suite(cfg.figure_case, 1)[0]
        fig_ppn_io.draw(case, Path(cfg.ppn), out / "fig_ppn_io.png")
        planner = instantiate(cfg.tree.planner, budget=int(cfg.tree.budget))
        root, path = fig_tree.search_tree(case, planner, instantiate(cfg.grasp), int(cfg.tree.seed))
        fig_tree.draw(root, path, out / "fig_tree.png",
                      f"MORE-{cfg.tree.budget} search on {case.name} (N visits, Q best return, P prior)")
        lines += ["![PPN input and output](fig_ppn_io.png)\n", "![guided search tree](fig_tree.png)\n"]
    if Path(cfg.push_data).is_dir():
        fig_ppn_labels.draw(Path(cfg.push_data), out / "fig_ppn_labels.png")
        lines += ["![a PPN training record](fig_ppn_labels.png)\n"]
    return lines


def _flat(metrics: dict) -> str:
    """``k v, ...``; a nested dict (one per grasp evaluator) as ``name: (k v, ...)``."""
    def one(k, v) -> str:
        if isinstance(v, dict):
            return f"{k}: ({_flat(v)})"
        return f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}"
    return ", ".join(one(k, v) for k, v in metrics.items() if not isinstance(v, list))


@hydra.main(config_path=CONF, config_name="report", version_base="1.3")
def main(cfg: DictConfig) -> None:
    print(build(cfg))


if __name__ == "__main__":
    main()
