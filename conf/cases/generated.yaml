# The project's own benchmark suites (stand-ins for the paper's held-back 22 hard cases): tightly
# packed adversarial cases whose start state needs a push, then easy ones; cached as case files.
_target_: more.scenes.generated_cases
seed: 0
adversarial: 22
easy: 0
folder: runs/cases/generated-s${cases.seed}-a${cases.adversarial}-e${cases.easy}
