# The PPN-only baseline (docs/REFERENCE.md §11): no search; grasp above the threshold, otherwise
# execute the candidate push the trained PPN scores best.
_target_: more.planning.planners.PPNPlanner
name: ppn
budget: 0             # nothing is searched
prior:
  _target_: more.learning.ppn.prior.PPNPrior
  model_dir: runs/train_ppn/stage2   # a train_ppn output folder (model.json + model.pt)
  device: ${oc.select:device,auto}   # the root config's device (auto | cpu | cuda)
