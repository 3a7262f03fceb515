# @package grasp
# The profile's planning evaluator by name (params grasp.planning): the stages' grasp@grasp.planning
# default (conf/grasp/gpn.yaml), `grasp@grasp.planning=gpn` in dvc.yaml's commands.
planning: gpn
