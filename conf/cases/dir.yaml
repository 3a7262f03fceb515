# Every case file of a folder: cases=dir cases.path=<folder>
_target_: more.scenes.cases_from_dir
path: null
