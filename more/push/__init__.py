"""The push prediction network's data and use: the push frame and labels (labels.py), the tree
dataset (store.py), MCTS collection (collect.py), training (train.py) and the prior (prior.py).
The networks themselves are in ``more.nets.ppn``."""
