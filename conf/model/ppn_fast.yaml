# CPU default push network (more/nets/ppn.py: PPNFast): half resolution, narrow ResNet-18-FPN.
name: ppn_fast
kwargs: {}
