"""Tree search over a transition model and a prior, independent of the simulator (docs/DESIGN.md §2):
``types`` (what the search sees and returns), ``rules`` (MCTS and MORE as two named rule sets),
``driver`` (one search loop, serial or parallel)."""

from more.search.driver import search
from more.search.rules import MCTS, MORE, RULES, Rules
from more.search.types import Node, Prior, SearchConfig, SearchResult, SearchStats, Step, TransitionModel, UniformPrior

__all__ = ["search", "MCTS", "MORE", "RULES", "Rules", "Node", "Prior", "SearchConfig", "SearchResult", "SearchStats",
           "Step", "TransitionModel", "UniformPrior"]
