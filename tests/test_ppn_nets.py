"""PPN architectures: shapes, the reference head's details, a near-zero untrained output, folding."""

import torch
from torch import nn

from more.learning.backbone import count_parameters
from more.learning.ppn.net import PPNPaper, PPNState, build_ppn


def test_paper_ppn_matches_the_reference_layout():
    torch.manual_seed(0)
    m = PPNPaper().eval()
    assert m.backbone.body.conv1.in_channels == 2
    assert len(m.backbone.body.layer3) == 6  # ResNet-34: 3, 4, 6, 3 blocks
    head_convs = [c for c in m.head.modules() if isinstance(c, nn.Conv2d)]
    assert [c.kernel_size for c in head_convs] == [(3, 3), (3, 3), (1, 1), (1, 1)]
    assert all(c.bias is None and c.padding == (0, 0) for c in head_convs)
    assert [c.out_channels for c in head_convs] == [256, 128, 32, 1]
    with torch.no_grad():
        p2 = m.backbone(torch.zeros(1, 2, 320, 320))
        assert p2.shape == (1, 256, 80, 80)
        assert m.head.block1(p2).shape[-1] == 76  # unpadded convs, stretched back by the upsampling
        assert m(torch.rand(1, 2, 320, 320)).shape == (1, 1, 320, 320)


def test_state_ppn_reads_the_state_once_and_starts_near_zero():
    torch.manual_seed(0)
    m = build_ppn("ppn_state").eval()
    assert isinstance(m, PPNState) and m.frame == "state" and (m.input_size, m.directions) == (224, 16)
    x = torch.zeros(3, 2, 224, 224)  # an obstacle (label 50) and the target, as state_input draws them
    x[:, 1, 60:80, 60:80] = 50 / 255
    x[:, :, 90:100, 70:90] = 1.0
    with torch.no_grad():
        y = m(x)
    assert y.shape == (3, 16, 56, 56) and y.abs().mean() < 0.1
    assert count_parameters(m) < count_parameters(PPNPaper()) / 20
    cl = build_ppn("ppn_state").eval().to(memory_format=torch.channels_last)
    cl.load_state_dict(m.state_dict())
    x = torch.rand(2, 2, 224, 224)
    with torch.no_grad():
        torch.testing.assert_close(cl(x), m(x), rtol=1e-4, atol=1e-5)


def test_batchnorm_folding_keeps_the_outputs():
    import copy  # noqa: PLC0415

    from more.learning.backbone import fuse_batchnorm  # noqa: PLC0415

    torch.manual_seed(0)
    m = build_ppn("ppn_state")
    for bn in (b for b in m.modules() if isinstance(b, nn.BatchNorm2d)):  # non-trivial statistics
        bn.running_mean.uniform_(-0.5, 0.5)
        bn.running_var.uniform_(0.5, 2.0)
        bn.weight.data.uniform_(0.5, 1.5)
        bn.bias.data.uniform_(-0.2, 0.2)
    m.eval()
    fused = fuse_batchnorm(copy.deepcopy(m))
    assert not any(isinstance(b, nn.BatchNorm2d) for b in fused.modules())
    x = torch.rand(3, 2, 224, 224)
    with torch.no_grad():
        torch.testing.assert_close(fused(x), m(x), rtol=1e-4, atol=1e-5)
    try:
        fuse_batchnorm(build_ppn("ppn_state").train())
    except ValueError as e:
        assert "eval" in str(e)
    else:
        raise AssertionError("a training-mode network must be refused")
