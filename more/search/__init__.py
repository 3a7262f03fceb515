"""Tree search over a transition model and a prior, independent of the simulator (DESIGN §2)."""

from more.search.mcts import search
from more.search.types import Node, Prior, SearchConfig, SearchResult, SearchStats, Step, TransitionModel, UniformPrior

__all__ = ["search", "Node", "Prior", "SearchConfig", "SearchResult", "SearchStats", "Step", "TransitionModel",
           "UniformPrior"]
