# The paper's grasp network (ResNet-18 FPN, 16 input rotations): the GPU configuration.
name: gpn_paper
kwargs: {}
