# CPU default grasp network (more/nets/gpn.py: GPNFast): 16 orientations out of one forward.
name: gpn_fast
kwargs: {}
