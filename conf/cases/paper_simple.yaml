# The paper's 10 simple cases (Table II), read from ../shared/paper-cases/simple when present.
suite: paper_simple
_target_: more.world.suites.paper_suite
folder: simple
