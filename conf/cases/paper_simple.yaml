# The paper's 10 simple cases (Table II), read from ../shared/paper-cases/simple when present.
_target_: more.world.suites.paper_suite
folder: simple
