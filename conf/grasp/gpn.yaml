# The trained grasp network alone (target pixels only), from the train_gpn stage's output.
_target_: more.learning.gpn.evaluator.GPNGrasp
model_dir: runs/train_gpn
post_checks: none
device: ${oc.select:device,auto}   # the root config's device (auto | cpu | cuda)
