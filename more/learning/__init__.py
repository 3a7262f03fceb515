"""What the system learns: the grasp network (``gpn``) and the push network (``ppn``), each with its
net, data, training and use in the search; the shared ResNet-FPN (``backbone``) and the training
checkpoints (``checkpoint``). Nothing here runs an episode: data that comes from search is collected
by ``more.evaluation.collect``."""
