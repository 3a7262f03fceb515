"""The paper's PPN figure: the network's two inputs for the best-scored push of a state
(segmentation and target mask, in that push's frame: padded, rotated so the push points right), the
output Q map in the jet colormap with the best pixel circled and a 10 cm arrow, and every candidate
push drawn on the scene in the colour of its value."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from more.learning.ppn.labels import PADDED, VALUE_MAX, ppn_input, start_in_push_frame, state_images
from more.learning.ppn.prior import geometry, load_model, score_pushes
from more.world.cases import Case
from more.world.pushes import sample_pushes
from more.world.world import World
from reports.plotting import plt, save

PUSH_PX = 50
"""10 cm at 2 mm per pixel."""


def draw(case: Case, model_dir: Path, out: Path, seed: int = 0) -> Path:
    with World() as world:
        world.load(case)
        obs = world.observe()
    model = load_model(model_dir, "cpu")
    pushes = sample_pushes(obs, np.random.default_rng(seed))
    target, objects = state_images(obs)
    shapes = [geometry(p) for p in pushes]
    values = score_pushes(model, target, objects, shapes)
    best = int(np.argmax(values))
    x = torch.from_numpy(ppn_input(target, objects, [shapes[best]], model.input_size))
    with torch.inference_mode():
        q = model(x)[0, 0].float().numpy()
    display = ppn_input(target, objects, [shapes[best]], PADDED)[0]
    sr, sc = start_in_push_frame(shapes[best])
    fig, ax = plt.subplots(1, 4, figsize=(17, 4.4))
    ax[0].imshow(display[1], cmap="nipy_spectral")
    ax[0].set_title("input: segmentation (push frame)")
    ax[1].imshow(display[0], cmap="gray")
    ax[1].set_title("input: target mask (push frame)")
    im = ax[2].imshow(q, cmap="jet", vmin=0, vmax=VALUE_MAX)
    ax[2].add_patch(plt.Circle((sc, sr), 5, fill=False, color="white", linewidth=2))
    ax[2].arrow(sc, sr, PUSH_PX, 0, color="white", width=1.2, head_width=7, length_includes_head=True)
    ax[2].set_title(f"output Q map (best push {values[best]:.2f})")
    fig.colorbar(im, ax=ax[2], fraction=0.046)
    ax[3].imshow(obs.color)
    norm = plt.Normalize(0, VALUE_MAX)
    for k in np.argsort(values):  # best drawn last, on top
        p = pushes[k]
        ax[3].annotate("", xy=(p.end[1], p.end[0]), xytext=(p.start[1], p.start[0]),
                       arrowprops=dict(arrowstyle="->", color=plt.cm.jet(norm(values[k])),
                                       lw=2.5 if k == best else 1.0))
    ax[3].set_xlim(0, obs.shape[1])
    ax[3].set_ylim(obs.shape[0], 0)
    ax[3].set_title(f"{len(pushes)} candidates, coloured by value")
    for a in ax:
        a.set_xticks([])
        a.set_yticks([])
    fig.suptitle(f"PPN on {case.name} ({model_dir})", fontsize=10)
    fig.tight_layout()
    return save(fig, out)
