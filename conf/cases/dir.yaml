# Every case file of a folder: cases=dir cases.path=<folder>
suite: dir-${basename:${.path}}   # the folder's name: runs of two folders never share an out
_target_: more.world.suites.cases_from_dir
path: null
