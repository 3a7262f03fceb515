"""Tree search over a transition model and a prior, independent of the simulator (docs/DESIGN.md §2):
``types`` (what the search sees and returns), ``rules`` (MCTS and MORE as two rule-set values),
``config`` (a search's rule set and numbers), ``driver`` (one search loop, serial or parallel)."""

from more.search.config import SearchConfig
from more.search.driver import search
from more.search.rules import MCTS, MORE, Rules
from more.search.types import Node, Prior, SearchResult, SearchStats, Step, TransitionModel, UniformPrior

__all__ = ["search", "MCTS", "MORE", "Rules", "Node", "Prior", "SearchConfig", "SearchResult", "SearchStats",
           "Step", "TransitionModel", "UniformPrior"]
