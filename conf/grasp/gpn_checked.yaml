# The trained grasp network with the analytic post-checks of reference-facts §7 (as the reference runs).
_target_: more.grasp.gpn.GPNGrasp
model_dir: runs/train_gpn
post_checks: true
device: auto
