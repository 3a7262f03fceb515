"""The interleaving (lifelong) loop, one round (``more.evaluation.lifelong``, ``conf/lifelong.yaml``)::

    python -m pipelines.lifelong round=1 prev=runs/train_ppn/stage2 'data=[runs/push_data]'  # -> runs/manual/lifelong
    python -m pipelines.lifelong round=2 prev=runs/manual/lifelong/round-1/ppn \\
        'data=[runs/push_data,runs/manual/lifelong/round-1/data]'
    python -m pipelines.lifelong rounds=3     # rounds 1..3 in sequence under root=runs/manual/lifelong

Prints each round's collection, fine-tune and evaluation (actions and time), then the rounds table
(round 0 included when its outputs exist). A finished round run again does no work. Defaults are the
profile's (``conf/lifelong.yaml``); the lifelong@<k> stages write ``runs/lifelong/round-<k>`` (root=runs/lifelong).
"""

from __future__ import annotations

import logging
from pathlib import Path

import hydra
import pandas as pd
from omegaconf import DictConfig, OmegaConf

from more.evaluation import lifelong
from more.evaluation.collect import shard_specs
from more.evaluation.episode import TrialSetup
from more.evaluation.lifelong import Round, RoundWork, RoundZero
from more.infra.fanout import Fanout
from more.learning.ppn.train import PPNTrainConfig
from pipelines.compose import case_suite, play_stamp
from pipelines.play import trial_setup

CONF = str(Path(__file__).resolve().parents[1] / "conf")
log = logging.getLogger(__name__)


def for_round(cfg: DictConfig, r: Round) -> DictConfig:
    """``cfg`` with this round's index, previous PPN, data and folder (the planners' model dirs follow)."""
    c = cfg.copy()
    c.round, c.prev, c.data, c.out = r.index, str(r.prev), [str(d) for d in r.data], str(r.out)
    return c


def work_of(c: DictConfig, r: Round) -> RoundWork:
    """What round ``r`` plays, built from its config (``for_round``)."""
    arrangements = lifelong.round_arrangements(lambda n: case_suite(c.collect.cases, n_cases=n), int(c.collect.base),
                                               int(c.collect.arrangements), r.index)
    specs = shard_specs(arrangements, list(c.collect.switches), int(c.collect.trials), int(c.seed))
    # The trees are the PPN's labels: every round's under round 0's evaluators (collect_push's), so
    # that a label means the same in each round's data; the evaluation uses the pipeline's.
    collecting = c.copy()
    collecting.grasp = c.collect.grasp

    def evaluation(ppn_dir: Path) -> TrialSetup:
        node = c.evaluate.planner.copy()
        node.prior.model_dir = str(ppn_dir)
        return trial_setup(c, planner=node)

    cases = OmegaConf.to_container(c.evaluate.cases, resolve=True)
    # the round trains the evaluated model: run_round adds its digest to the evaluation's stamp
    eval_stamp = play_stamp(c, c.evaluate.planner, model=False, code=True,
                            extra={"cases": cases, "limit": int(c.evaluate.limit), "trials": int(c.evaluate.trials)})
    return RoundWork(specs=specs, collect=trial_setup(c, planner=c.collect.planner, grasp=c.collect.grasp),
                     collect_stamp=play_stamp(collecting, c.collect.planner),
                     train=PPNTrainConfig(**OmegaConf.to_container(c.train, resolve=True)),
                     eval_cases=case_suite(c.evaluate.cases, int(c.evaluate.limit)), evaluation=evaluation,
                     eval_stamp=eval_stamp, seed=int(c.seed), trials=int(c.evaluate.trials),
                     fan=Fanout(str(c.collect.executor), int(c.collect.workers),
                                OmegaConf.to_container(c.ray, resolve=True)))


def round_zero(cfg: DictConfig) -> RoundZero:
    r0 = cfg.round0
    return RoundZero(Path(r0.data), Path(r0.stats), tuple(Path(d) for d in r0.train), Path(r0.eval))


@hydra.main(config_path=CONF, config_name="lifelong", version_base="1.3")
def main(cfg: DictConfig) -> None:
    done = []
    for r in lifelong.rounds(cfg.prev, list(cfg.data), cfg.root, int(cfg.rounds), int(cfg.round), cfg.out):
        state = lifelong.run_round(r, work_of(for_round(cfg, r), r))
        work = state["work"]
        log.info("%s\n  this run: %d shards collected, %s, %d trials evaluated", lifelong.round_line(state),
                 work["shards"], "fine-tuned" if work["trained"] else "fine-tune already done", work["trials"])
        done.append(r.out)
    with pd.option_context("display.width", 200, "display.max_columns", 20):
        table = lifelong.table(round_zero(cfg), done, int(cfg.evaluate.trials))
        log.info("rounds:\n%s", table.to_string(index=False, float_format=lambda v: f"{v:.3g}"))


if __name__ == "__main__":
    main()
