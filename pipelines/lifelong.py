"""The interleaving (lifelong) loop, one round (``more.lifelong``, ``conf/lifelong.yaml``)::

    python -m pipelines.lifelong round=1 prev=runs/train_ppn/stage2 'data=[runs/push_data]' out=runs/lifelong/round-1
    python -m pipelines.lifelong round=2 prev=runs/lifelong/round-1/ppn \\
        'data=[runs/push_data,runs/lifelong/round-1/data]' out=runs/lifelong/round-2
    python -m pipelines.lifelong rounds=3     # rounds 1..3 in sequence under root=runs/lifelong

Prints each round's collection, fine-tune and evaluation (actions and time), then the rounds table
(round 0 included when its outputs exist). A finished round run again does no work.
"""

from __future__ import annotations

from pathlib import Path

import hydra
import pandas as pd
from hydra.utils import instantiate
from omegaconf import DictConfig, OmegaConf

from more import lifelong
from more.episode import EpisodeConfig
from more.grasp import build_evaluators
from more.lifelong import Round, RoundWork
from more.push.collect import Collector, shard_specs
from more.push.train import PPNTrainConfig
from more.scenes import build_cases

CONF = str(Path(__file__).resolve().parents[1] / "conf")


def rounds_of(cfg: DictConfig) -> list[Round]:
    """``rounds`` > 0: rounds 1..rounds under ``root`` from ``prev`` and ``data``; else the one round given."""
    if int(cfg.rounds) > 0:
        return lifelong.chain(cfg.prev, list(cfg.data), cfg.root, int(cfg.rounds))
    return [Round(int(cfg.round), Path(cfg.prev), tuple(Path(d) for d in cfg.data), Path(cfg.out))]


def for_round(cfg: DictConfig, r: Round) -> DictConfig:
    """``cfg`` with this round's index, previous PPN, data and folder (the planners' model dirs follow)."""
    c = cfg.copy()
    c.round, c.prev, c.data, c.out = r.index, str(r.prev), [str(d) for d in r.data], str(r.out)
    return c


def _settings(node: DictConfig, cfg: DictConfig) -> dict:
    """How a piece is played, for its stamp: the planner without its model folder (the model's digest
    stands for it), the simulation, the grasp evaluators and the episode settings."""
    planner = OmegaConf.to_container(node, resolve=True)
    planner.get("prior", {}).pop("model_dir", None)
    return {"planner": planner, "sim": OmegaConf.to_container(cfg.sim, resolve=True),
            "grasp": OmegaConf.to_container(cfg.grasp, resolve=True), "max_actions": int(cfg.max_actions),
            "grasp_threshold": float(cfg.grasp_threshold)}


def work_of(c: DictConfig, r: Round) -> RoundWork:
    """What round ``r`` plays, from its config (``for_round``)."""
    grasp, planning_grasp = build_evaluators(c.grasp)
    episode = EpisodeConfig(int(c.max_actions), float(c.grasp_threshold))
    sim = instantiate(c.sim)
    arrangements = lifelong.round_arrangements(lambda n: instantiate(c.collect.cases, n_cases=n), int(c.collect.base),
                                      int(c.collect.arrangements), r.index)
    specs = shard_specs(arrangements, list(c.collect.switches), int(c.collect.trials), int(c.seed))
    collector = Collector(instantiate(c.collect.planner), sim, grasp, planning_grasp, episode)
    train = PPNTrainConfig(**OmegaConf.to_container(c.train, resolve=True))

    def planner(ppn_dir: Path):
        node = c.evaluate.planner.copy()
        node.prior.model_dir = str(ppn_dir)
        return instantiate(node)

    evaluation = {**_settings(c.evaluate.planner, c), "cases": OmegaConf.to_container(c.evaluate.cases, resolve=True),
                  "limit": int(c.evaluate.limit)}
    return RoundWork(specs=specs, collector=collector, collect_settings=_settings(c.collect.planner, c), train=train,
                     eval_cases=build_cases(c.evaluate.cases, int(c.evaluate.limit)), eval_planner=planner,
                     eval_settings=evaluation, sim=sim, grasp=grasp, planning_grasp=planning_grasp, episode=episode,
                     seed=int(c.seed), workers=int(c.collect.workers), trials=int(c.evaluate.trials))


def table_of(cfg: DictConfig, folders: list[Path]) -> pd.DataFrame:
    """The rounds table: round 0 (when its outputs exist) and ``folders``' rounds; round 0's evaluation
    restricted to the cases and trials the rounds were evaluated on."""
    r0 = cfg.round0
    round0 = None
    if Path(r0.data, "manifest.json").is_file() and all(Path(d, "metrics.csv").is_file() for d in r0.train):
        eps = Path(r0.eval, "episodes.csv")
        episodes = pd.read_csv(eps) if eps.is_file() else None
        first = Path(folders[0], "eval", "episodes.csv") if folders else None
        if episodes is not None and first is not None and first.is_file():
            cases = sorted(pd.read_csv(first)["case"].unique())
            episodes = lifelong.restrict(episodes, cases, int(cfg.evaluate.trials))
        round0 = lifelong.round0_row(Path(r0.data), [Path(d) for d in r0.train], episodes, Path(r0.stats))
    return lifelong.rounds_table(round0, folders)


@hydra.main(config_path=CONF, config_name="lifelong", version_base="1.3")
def main(cfg: DictConfig) -> None:
    done = []
    for r in rounds_of(cfg):
        c = for_round(cfg, r)
        state = lifelong.run_round(r, work_of(c, r))
        work = state["work"]
        print(f"{lifelong.round_line(state)}\n  this run: {work['shards']} shards collected, "
              f"{'fine-tuned' if work['trained'] else 'fine-tune already done'}, {work['trials']} trials evaluated")
        done.append(r.out)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        print(table_of(cfg, done).to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
