# @package grasp
# The profile's planning evaluator by name (params grasp.planning): the stages' grasp@grasp.planning
# default (conf/grasp/gpn_checked.yaml), `grasp@grasp.planning=gpn_checked` in dvc.yaml's commands.
planning: gpn_checked
