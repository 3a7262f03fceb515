"""The interleaving (lifelong) loop: search solves training arrangements, its trees extend the
dataset, the PPN fine-tunes on everything so far, the next round searches with the new PPN (the
paper's title; its §IV-C; the reference code trains the PPN offline once, docs/REFERENCE.md §9).

Round 0 is the rest of the pipeline: MCTS with the collection settings (``collect_push``:
``runs/push_data``) and the two training stages (``runs/train_ppn/stage2``), evaluated by the main
evaluation. Round k >= 1 (``run_round``), into ``<out>/``:

* ``data/``: MORE with round k-1's PPN as prior plays *new* training arrangements (the same generator
  continued: arrangements ``base + (k-1) n`` ... ``base + k n - 1``, so names never repeat across
  rounds and every shard's trial seed differs), every search tree stored as ``collect_push`` stores
  MCTS's (``more.evaluation.collect``);
* ``ppn/``: round k-1's PPN fine-tuned (``more.learning.ppn.train``, stage-2 settings, cosine annealing over
  its few epochs) on the union of rounds 0..k's datasets; the held-out split stays by arrangement
  name, so round 0's validation arrangements are never trained on;
* ``eval/``: MORE-N with the new PPN on an evaluation suite (``more.evaluation.trials``, no recordings);
* ``round.json``: what each piece did and how long it took (collection and evaluation seconds are
  summed over the runs that did work, so a resumed round keeps the time its work took).

Resumable: collection and evaluation resume as they always do; training resumes from its
checkpoint and is skipped once ``model.pt`` exists with the same settings and data (a stamp in
``round.json``); when either differs the round's PPN is trained again from scratch (from the
previous PPN), and an evaluation of another model is discarded, never mixed. A data folder
collected under other settings (another previous PPN included) is refused, as ``collect_push``
refuses one.
"""

from __future__ import annotations

import json
import re
import shutil
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import pandas as pd

from more.evaluation.collect import Collection, ShardSpec, collect
from more.evaluation.episode import TrialSetup
from more.evaluation.metrics import summarise
from more.evaluation.trials import RunLog, TrialPlan, evaluate
from more.infra.atomic import plain, write_json
from more.infra.fanout import Fanout
from more.infra.resume import read_rows
from more.infra.stamp import digest, file_digest
from more.learning.ppn.store import shard_paths
from more.learning.ppn.train import PPNTrainConfig, train
from more.world.cases import Case

ROUND_FILE = "round.json"
COLUMNS = ["round", "planner_collect", "arrangements", "new_transitions", "total_transitions", "train_s",
           "collect_s", "actions_per_case", "time_s", "completion", "grasp_success"]
"""``rounds.csv``'s contract; ``EXTRA`` follow."""
EXTRA = ["eval", "cases", "trials", "cases_unsolved"]


@dataclass(frozen=True)
class Round:
    """Round ``index`` (>= 1): ``prev`` the previous round's PPN folder, ``data`` the datasets of
    every earlier round, ``out`` this round's folder."""

    index: int
    prev: Path
    data: tuple[Path, ...]
    out: Path

    @property
    def data_dir(self) -> Path:
        return self.out / "data"

    @property
    def ppn_dir(self) -> Path:
        return self.out / "ppn"

    @property
    def eval_dir(self) -> Path:
        return self.out / "eval"

    @property
    def union(self) -> list[Path]:
        """The datasets the round's PPN trains on: every earlier round's and its own."""
        return [*self.data, self.data_dir]


def chain(prev: str | Path, data: Sequence[str | Path], root: str | Path, rounds: int) -> list[Round]:
    """Rounds 1..``rounds`` under ``root/round-<k>``, each from the one before: round 1 starts from
    ``prev`` and ``data`` (round 0's), round k from round k-1's PPN and every dataset before it."""
    out, last, seen = [], Path(prev), [Path(d) for d in data]
    for k in range(1, rounds + 1):
        r = Round(k, last, tuple(seen), Path(root) / f"round-{k}")
        out.append(r)
        last, seen = r.ppn_dir, r.union
    return out


def round_arrangements(make: Callable[[int], Sequence[Case]], base: int, per_round: int, k: int) -> list[Case]:
    """Round ``k``'s new arrangements: indices ``base + (k-1) per_round`` ... of the seeded generator
    ``make(n)`` (its first n arrangements; arrangement i depends only on i, ``more.world.suites.training_suite``)."""
    if k < 1 or per_round < 1:
        raise ValueError(f"round {k} with {per_round} arrangements: rounds start at 1 with at least one")
    first = base + (k - 1) * per_round
    return list(make(first + per_round))[first:first + per_round]


def rounds(prev: str | Path, data: Sequence[str | Path], root: str | Path, count: int, index: int,
           out: str | Path) -> list[Round]:
    """The rounds one run plays: ``count`` > 0 chains rounds 1..count under ``root`` (``chain``);
    otherwise the single round ``index`` into ``out``."""
    if count > 0:
        return chain(prev, data, root, count)
    return [Round(int(index), Path(prev), tuple(Path(d) for d in data), Path(out))]


@dataclass(frozen=True)
class RoundWork:
    """How a round is played.

    Attributes:
        specs: the collection's shards (``shard_specs`` of the round's new arrangements).
        collect: what the shards are played with (its planner's prior is the previous PPN).
        collect_stamp: the collection's settings (``more.infra.stamp``); the previous PPN's digest is
            added here.
        train: the fine-tune's training config (``model``, ``model_kwargs`` and ``init`` are taken from
            the previous PPN).
        eval_cases: the evaluation suite.
        evaluation: the evaluation's setup for a round's PPN folder (MORE-N with that PPN as prior).
        eval_stamp: the evaluation's settings (the new PPN's digest is added here).
        seed: the collection's and the evaluation's base seed.
        trials: evaluation trials per case.
        fan: where the collection's workers run (the evaluation runs in this process, for its times).
    """

    specs: Sequence[ShardSpec]
    collect: TrialSetup
    collect_stamp: dict
    train: PPNTrainConfig
    eval_cases: Sequence[Case]
    evaluation: Callable[[Path], TrialSetup]
    eval_stamp: dict
    seed: int = 0
    trials: int = 1
    fan: Fanout = Fanout(workers=2)


def finetune_config(base: PPNTrainConfig, prev: Path) -> PPNTrainConfig:
    """``base`` starting from ``prev``'s weights with ``prev``'s architecture (``model.json``)."""
    spec = json.loads((prev / "model.json").read_text())
    return replace(base, model=spec["model"], model_kwargs=dict(spec.get("kwargs") or {}), init=str(prev / "model.pt"))


def manifest(folder: Path) -> dict:
    return json.loads((folder / "manifest.json").read_text())


def arrangements(folder: Path) -> int:
    """Distinct arrangements among a dataset folder's shards."""
    return len({json.loads((p / "meta.json").read_text())["arrangement"] for p in shard_paths(folder)})


def read_state(out: Path) -> dict:
    path = out / ROUND_FILE
    return json.loads(path.read_text()) if path.is_file() else {}


def write_state(out: Path, state: dict) -> None:
    out.mkdir(parents=True, exist_ok=True)
    write_json(out / ROUND_FILE, state)


def run_round(r: Round, w: RoundWork, progress: bool = True) -> dict:
    """Play round ``r`` (or finish it); returns ``round.json``'s content plus ``work``: what this call
    did (``shards`` collected, ``trained``, evaluation ``trials`` played)."""
    if r.index < 1:
        raise ValueError("round 0 is collect_push + train_ppn; lifelong rounds start at 1")
    state = read_state(r.out)
    state.update(round=r.index, prev=str(r.prev), data=[str(d) for d in r.data])
    work = {"shards": 0, "trained": False, "trials": 0}

    # (a) the round's planner (MORE with the previous PPN) solves the round's arrangements
    settings = {**w.collect_stamp, "inputs": {**w.collect_stamp["inputs"], "prior": file_digest(r.prev / "model.pt")}}
    res = collect(Collection(r.data_dir, w.seed, settings), w.specs, w.collect, w.fan, progress=progress)
    run = res["run"]
    work["shards"] = run["shards"]
    if run["shards"]:
        state["collect_s"] = round(state.get("collect_s", 0.0) + run["seconds"], 2)
    state["collect"] = {"planner": w.collect.label.upper(),
                        "shards": res["shards"], "records": res["records"], "decisions": res["decisions"],
                        "arrangements": arrangements(r.data_dir), "workers": w.fan.workers}
    state.setdefault("collect_s", 0.0)
    write_state(r.out, state)

    # (b) fine-tune the previous PPN on every round's data
    config = finetune_config(w.train, r.prev)
    manifests = [manifest(d) for d in r.union]
    stamp = digest({"config": asdict(config), "prev": file_digest(r.prev / "model.pt"),
                    "data": [[str(d), m["config"], m["seed"], m["records"], m["shards"]]
                             for d, m in zip(r.union, manifests, strict=True)]})
    trained = state.get("train", {})
    if trained.get("stamp") != stamp:  # other settings or data: start over from the previous PPN
        shutil.rmtree(r.ppn_dir, ignore_errors=True)
        trained = {"stamp": stamp, "done": False, "wall_s": 0.0}
    if not (trained.get("done") and (r.ppn_dir / "model.pt").is_file()):
        state["train"] = trained
        write_state(r.out, state)  # the stamp first: a killed fine-tune resumes from its checkpoint
        t0 = time.perf_counter()
        final = train(r.union, r.ppn_dir, config, progress=progress)
        trained = {**trained, "done": True, "wall_s": round(trained.get("wall_s", 0.0) + time.perf_counter() - t0, 2),
                   "epochs": config.epochs, "union_records": sum(m["records"] for m in manifests),
                   "train_records": final.get("train_records"), "val_records": final.get("val_records")}
        work["trained"] = True
    state["train"] = trained
    write_state(r.out, state)

    # (c) evaluate MORE-N with the new PPN
    settings = {**w.eval_stamp, "inputs": {**w.eval_stamp.get("inputs", {}),
                                           "prior": file_digest(r.ppn_dir / "model.pt")}}
    eval_stamp = digest(settings)
    same = state.get("eval", {}).get("stamp") == eval_stamp
    if not same:  # episodes of another model are never resumed: the old log is moved aside
        state["eval"] = {"stamp": eval_stamp, "wall_s": 0.0}
        write_state(r.out, state)
    log = r.eval_dir / "episodes.jsonl"
    before = _lines(log) if same else 0
    t0 = time.perf_counter()
    episodes = evaluate(w.eval_cases, w.evaluation(r.ppn_dir), TrialPlan(w.trials, w.seed, "none"),
                        RunLog(r.eval_dir, settings, same))
    work["trials"] = _lines(log) - before
    if work["trials"]:
        state["eval"]["wall_s"] = round(state["eval"]["wall_s"] + time.perf_counter() - t0, 2)
    state["summary"] = plain(summarise(episodes).iloc[0].to_dict())
    write_state(r.out, state)
    return {**state, "work": work}


def _lines(path: Path) -> int:
    return len(read_rows(path)) if path.is_file() else 0


def epoch_seconds(*train_dirs: Path) -> float:
    """Seconds of the training epochs (``metrics.csv``'s ``seconds``) of these training folders."""
    return float(sum(pd.read_csv(d / "metrics.csv")["seconds"].sum() for d in train_dirs))


def _eval_figures(episodes: pd.DataFrame | None) -> dict:
    if episodes is None or episodes.empty:
        return {c: float("nan") for c in ("actions_per_case", "time_s", "completion", "grasp_success")} | \
            {"eval": None, "cases": 0, "trials": 0, "cases_unsolved": 0}
    s = summarise(episodes).iloc[0]
    return {"actions_per_case": float(s["actions_per_case"]), "time_s": float(s["time_s"]),
            "completion": float(s["completion"]), "grasp_success": float(s["grasp_success"]),
            "eval": f"{str(s['planner']).upper()}-{int(s['budget'])}", "cases": int(s["cases"]),
            "trials": int(s["trials"]), "cases_unsolved": int(s["cases_unsolved"])}


def round0_row(data: Path, train_dirs: Sequence[Path], episodes: pd.DataFrame | None,
               stats: Path | None = None) -> dict:
    """Round 0 (collect_push's MCTS data, train_ppn's two stages, the main evaluation's ``episodes``
    of MORE-N, already restricted to the rounds' cases and trials): a ``rounds.csv`` row.
    ``collect_s`` is the collection's last run (``stats``, ``<data>.stats.json``), NaN without it."""
    m = manifest(data)
    settings = m.get("settings", {})
    label = planner_label(settings.get("config", settings).get("planner"))
    timed = stats is not None and stats.is_file()
    collect_s = float(json.loads(stats.read_text())["seconds"]) if timed else float("nan")
    return {"round": 0, "planner_collect": label, "arrangements": arrangements(data),
            "new_transitions": int(m["records"]), "total_transitions": int(m["records"]),
            "train_s": epoch_seconds(*train_dirs), "collect_s": collect_s, **_eval_figures(episodes)}


def planner_label(planner: dict | str | None) -> str:
    """``MCTS-300`` from a collection's planner settings: a config (``collect_push``) or the
    ``repr`` of a ``TreePlanner`` (``more.evaluation.collect.default_settings``)."""
    if isinstance(planner, dict):
        return f"{str(planner.get('name', '?')).upper()}-{planner.get('budget', '?')}"
    found = re.search(r"name='(\w+)', budget=(\d+)", str(planner))
    return f"{found[1].upper()}-{found[2]}" if found else "?"


def round_row(out: Path) -> dict:
    """Round k's ``rounds.csv`` row from its folder (``round.json``, data manifest, PPN metrics,
    evaluation episodes), every figure recomputed from the files."""
    state = read_state(out)
    if not state:
        raise FileNotFoundError(f"{out / ROUND_FILE}: no lifelong round here (python -m pipelines.lifelong)")
    m = manifest(out / "data")
    eps = out / "eval" / "episodes.csv"
    return {"round": int(state["round"]), "planner_collect": state["collect"]["planner"],
            "arrangements": arrangements(out / "data"), "new_transitions": int(m["records"]),
            "total_transitions": int(state["train"]["union_records"]), "train_s": epoch_seconds(out / "ppn"),
            "collect_s": float(state["collect_s"]),
            **_eval_figures(pd.read_csv(eps) if eps.is_file() else None)}


def restrict(episodes: pd.DataFrame, cases: Sequence[str] | None, trials: int | None) -> pd.DataFrame:
    """The episodes of ``cases`` (None: all) and trials ``0..trials-1`` (None: all)."""
    keep = np.ones(len(episodes), bool)
    if cases is not None:
        keep &= episodes["case"].isin(list(cases)).to_numpy()
    if trials is not None:
        keep &= (episodes["trial"] < trials).to_numpy()
    return episodes[keep].reset_index(drop=True)


def rounds_table(round0: dict | None, rounds: Sequence[Path]) -> pd.DataFrame:
    """``rounds.csv``: round 0's row (``round0_row``, or none) and one row per round folder."""
    rows = ([round0] if round0 is not None else []) + [round_row(Path(r)) for r in rounds]
    return pd.DataFrame(rows, columns=COLUMNS + EXTRA)


@dataclass(frozen=True)
class RoundZero:
    """Where round 0's outputs are: collect_push's dataset and its timing (``stats``), train_ppn's
    training folders, and the main evaluation folder of MORE-N on the rounds' suite."""

    data: Path
    stats: Path
    train: tuple[Path, ...]
    eval: Path


def table(zero: RoundZero, folders: Sequence[Path], trials: int) -> pd.DataFrame:
    """The rounds table: round 0 (when its outputs exist) and the rounds in ``folders``; round 0's
    evaluation restricted to the cases the first round was evaluated on and to ``trials`` trials."""
    round0 = None
    if (zero.data / "manifest.json").is_file() and all((d / "metrics.csv").is_file() for d in zero.train):
        eps = zero.eval / "episodes.csv"
        episodes = pd.read_csv(eps) if eps.is_file() else None
        first = Path(folders[0]) / "eval" / "episodes.csv" if folders else None
        if episodes is not None and first is not None and first.is_file():
            episodes = restrict(episodes, sorted(pd.read_csv(first)["case"].unique()), trials)
        round0 = round0_row(zero.data, list(zero.train), episodes, zero.stats)
    return rounds_table(round0, folders)


def round_line(state: dict) -> str:
    """One round's actions and times in a line (what ``pipelines.lifelong`` prints)."""
    c, t, s, e = state["collect"], state["train"], state["summary"], state["eval"]
    actions = "-" if s["actions_per_case"] is None else f"{s['actions_per_case']:.2f}"
    return (f"round {state['round']}: {c['planner']} collected {c['shards']} shards / {c['records']} transitions "
            f"({c['arrangements']} arrangements) in {state['collect_s']:.0f} s; fine-tune {t['epochs']} epoch(s) on "
            f"{t['union_records']} transitions in {t['wall_s']:.0f} s; {str(s['planner']).upper()}-{s['budget']} on "
            f"{s['cases']} cases x {s['trials']}: {actions} actions per case, {s['time_s']:.2f} s per case, "
            f"completion {s['completion']:.1%} (evaluation {e['wall_s']:.0f} s)")


__all__ = ["COLUMNS", "Round", "RoundWork", "RoundZero", "chain", "finetune_config", "round0_row", "round_arrangements",
           "round_line", "round_row", "rounds", "rounds_table", "restrict", "run_round", "table"]
