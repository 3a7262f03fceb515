# The trained grasp network with the analytic post-checks of reference-facts §7 plus the friction-cone
# face test (post_checks: reference = the reference's checks only; none = target pixels only).
_target_: more.grasp.gpn.GPNGrasp
model_dir: runs/train_gpn
post_checks: stable
device: auto
