# @package grasp
# The profile's execution evaluator by name (params grasp.execution): the stages' grasp@grasp.execution
# default (conf/grasp/gpn_checked.yaml), `grasp@grasp.execution=gpn_checked` in dvc.yaml's commands.
execution: gpn_checked
