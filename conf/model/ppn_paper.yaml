# The paper's push network (more/learning/ppn/net.py: PPNPaper): ResNet-34-FPN at 320, for GPU use.
name: ppn_paper
kwargs: {}
