# CPU default grasp network (more/learning/gpn/net.py: GPNFast): 16 orientations out of one forward.
name: gpn_fast
kwargs: {}
