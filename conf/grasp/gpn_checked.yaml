# The trained grasp network with the analytic post-checks of docs/REFERENCE.md §7 plus the friction-cone
# face test (post_checks: reference = the reference's checks only; none = target pixels only).
_target_: more.learning.gpn.evaluator.GPNGrasp
model_dir: runs/train_gpn
post_checks: stable
device: ${oc.select:device,auto}   # the root config's device (auto | cpu | cuda)
