"""Planning on the simulator: the planning world as the search's transition model (``model``; the
pooled variant of the parallel search, ``pooled`` over ``pool``'s worker processes) and the planners
an episode asks for a push (``planners``: tree search, or the PPN alone)."""
