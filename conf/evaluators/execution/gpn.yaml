# @package grasp
# The profile's execution evaluator by name (params grasp.execution): the stages' grasp@grasp.execution
# default (conf/grasp/gpn.yaml), `grasp@grasp.execution=gpn` in dvc.yaml's commands.
execution: gpn
