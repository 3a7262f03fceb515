"""The settings of one search: its rule set (``more.search.rules``) and the driver's numbers."""

from __future__ import annotations

from dataclasses import dataclass

from more.search.rules import MCTS, Rules


@dataclass(frozen=True)
class SearchConfig:
    """One search: its rule set and the driver's numbers.

    Attributes:
        budget: N_max, the number of iterations (one expansion plus its rollout each).
        rules: the rule set with its own parameters bound (``more.search.rules``: ``mcts(c, top_m)``,
            docs/REFERENCE.md §8, or ``more(top_m)``, §9, with the prior).
        max_depth: pushes a branch may hold (4 for MCTS; the reference's MORE runs 2).
        discount: gamma applied per level in rollouts and backpropagation (0.5).
        prior_max: eta, priors are clipped to [0, eta] where used (1.2).
        early_stop: stop at the first graspable level-1 child (level 2 once the root is fully
            expanded), but only after ``early_after`` iterations (-1: at once; 50 for collection).
        widen_below: widening: when ``budget`` iterations end and no root child's best return
            reaches this value (0: never), search ``budget`` iterations more, up to ``max_budget``
            in all; with the default discount, 0.5 means "no graspable state within two pushes".
        max_budget: the most iterations widening may reach (ignored when ``widen_below`` is 0).
    """

    budget: int = 50
    rules: Rules = MCTS
    max_depth: int = 4
    discount: float = 0.5
    prior_max: float = 1.2
    early_stop: bool = True
    early_after: int = -1
    widen_below: float = 0.0
    max_budget: int = 0

    def __post_init__(self) -> None:
        if self.budget < 1 or self.max_depth < 1:
            raise ValueError(f"budget and max_depth must be >= 1: {self}")
        if not isinstance(self.rules, Rules):
            raise TypeError(f"search.rules must be a Rules value (more.search.rules.mcts(...) or more(...); "
                            f"a config names its factory with _target_), got {self.rules!r}")
