# The paper's 63 training arrangements, read from ../shared/paper-cases/train when present.
suite: paper_train
_target_: more.world.suites.paper_suite
folder: train
