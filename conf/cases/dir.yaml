# Every case file of a folder: cases=dir cases.path=<folder>
_target_: more.world.suites.cases_from_dir
path: null
