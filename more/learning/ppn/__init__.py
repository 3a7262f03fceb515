"""The push prediction network: ``net`` (PPNFast, PPNPaper), ``labels`` (the push frame and the
labels of docs/REFERENCE.md §10), ``store`` (search trees on disk), ``train`` (two stages), ``prior``
(the trained network as the search's prior)."""
