# CPU default push network (more/learning/ppn/net.py: PPNFast): half resolution, narrow ResNet-18-FPN.
name: ppn_fast
kwargs: {}
