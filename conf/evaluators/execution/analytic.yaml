# @package grasp
# The profile's execution evaluator by name (params grasp.execution): the stages' grasp@grasp.execution
# default (conf/grasp/analytic.yaml), `grasp@grasp.execution=analytic` in dvc.yaml's commands.
execution: analytic
