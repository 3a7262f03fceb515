# CPU default push network (more/learning/ppn/net.py: PPNState): one forward per state, 16 direction
# channels read at each candidate's start pixel (ResNet-18 width 16, FPN 32, input 224).
name: ppn_state
kwargs: {}
