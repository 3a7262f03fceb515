# @package grasp
# The profile's planning evaluator by name (params grasp.planning): the stages' grasp@grasp.planning
# default (conf/grasp/analytic.yaml), `grasp@grasp.planning=analytic` in dvc.yaml's commands.
planning: analytic
