"""The grasp prediction network: ``net`` (GPNFast, GPNPaper), ``data`` (grasp trials in simulation),
``train``, ``evaluator`` (the trained network as a ``GraspEvaluator``)."""
