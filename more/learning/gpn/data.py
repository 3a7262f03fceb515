"""Self-supervised grasp data in simulation (docs/REFERENCE.md §7 "GPN training"), stored as shards.

A *scene* is 10 random blocks dropped on the table and settled (seeded by its index). On each scene
many grasps are tried from the same snapshot: analytic proposals (mostly successes), random pixels
on objects at random orientations (mostly failures) and, when given, the current model's best
grasps. Labels, in the GPN's output frame ``[16, H, W]`` (orientation i = closing axis at image
angle i pi/8):

* the executed (i, row, col): 1 if the object under the grasp centre was lifted, else 0 (weight 2
  for successes, as the reference doubles their loss);
* the same label at the opposite orientation i + 8 (the same jaw pose);
* 0 at every other orientation of that pixel whose finger footprint would land on something higher
  than 1 cm above the pads' lowest point (the reference's depth check).

One scene = one ``.npz`` shard written to a temporary file and renamed, so a killed collection leaves
only whole shards; a rerun skips them and regenerates the rest from the same seeds.
"""

from __future__ import annotations

import math
import zipfile
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
from tqdm import tqdm

from more.infra.atomic import atomic_write, write_json
from more.infra.fanout import Fanout
from more.infra.stamp import digest
from more.learning.datasets import DatasetError, check_manifest
from more.world.analytic_grasp import AnalyticGrasp, AnalyticGraspConfig
from more.world.blocks import GENERATED_SHAPES, PALETTE
from more.world.cases import Case, CaseObject
from more.world.config import SimConfig
from more.world.grasp import N_ORIENTATIONS, GraspEstimate, GraspEvaluator
from more.world.observation import Observation
from more.world.workspace import WORKSPACE
from more.world.world import World

KIND_EXECUTED, KIND_MIRROR, KIND_COLLISION = 0, 1, 2


@dataclass(frozen=True)
class CollectConfig:
    """How grasp-network training data is collected: dropped scenes, grasps tried in each."""

    objects: int = 10
    """Blocks per scene."""
    trials: int = 40
    """Grasps tried per scene."""
    analytic: float = 0.4
    """Fraction of the trials proposed by the analytic evaluator (each object in turn as the target)."""
    model: float = 0.0
    """Fraction of the trials proposed by the model; the rest are random object pixels at random
    orientations."""
    margin: float = 0.1
    """Metres kept from the workspace edge when dropping."""
    drop_height: float = 0.05
    """Height of the lowest block, metres."""
    collision_clearance: float = 0.01
    """Metres above the pads' lowest point that count as a finger collision."""
    tipped: float = 0.0
    """Share of blocks dropped at a random roll and pitch, so that some settle on a side face or
    leaning on another (a failed grasp leaves the target so, and a network that never saw it scores
    it low)."""

    def digest(self) -> str:
        return digest(asdict(self))


def drop_scene(index: int, seed: int, config: CollectConfig) -> Case:
    """``config.objects`` random blocks above random points, stacked 5 cm apart in height so none
    starts inside another (10 cm with ``tipped``: a block on its side stands up to 9 cm tall); they
    fall and settle when loaded."""
    rng = np.random.default_rng([seed, index])
    spacing = 0.05 if config.tipped == 0 else 0.1
    (x0, x1), (y0, y1), _ = WORKSPACE.bounds
    objs = []
    for k in range(config.objects):
        shape = GENERATED_SHAPES[int(rng.integers(len(GENERATED_SHAPES)))]
        x = float(rng.uniform(x0 + config.margin, x1 - config.margin))
        y = float(rng.uniform(y0 + config.margin, y1 - config.margin))
        rgb = tuple(c / 255 for c in PALETTE[k % len(PALETTE)])
        yaw = float(rng.uniform(-math.pi, math.pi))
        roll = pitch = 0.0
        if config.tipped > 0 and rng.random() < config.tipped:  # no draw at 0: untipped scenes stay as they were
            roll, pitch = (float(a) for a in rng.uniform(-math.pi, math.pi, 2))
        objs.append(CaseObject(shape, rgb, (x, y, config.drop_height + spacing * k), (roll, pitch, yaw)))
    return Case(tuple(objs), name=f"scene-{index:05d}")


def finger_offsets(config: AnalyticGraspConfig | None = None) -> list[np.ndarray]:
    """Pixel offsets ``[m, 2]`` (d_row, d_col) under both finger footprints, per orientation 0..7."""
    config = config or AnalyticGraspConfig()
    along = np.concatenate([np.arange(-config.finger_outer, -config.finger_inner + 1),
                            np.arange(config.finger_inner, config.finger_outer + 1)])
    across = np.arange(-config.finger_half_width, config.finger_half_width + 1)
    a, b = np.meshgrid(along, across, indexing="ij")
    out = []
    for i in range(N_ORIENTATIONS // 2):
        t = i * math.pi / (N_ORIENTATIONS // 2)
        d = a.ravel()[:, None] * np.array([math.sin(t), math.cos(t)]) + b.ravel()[:, None] * np.array(
            [math.cos(t), -math.sin(t)])
        out.append(np.unique(np.rint(d).astype(int), axis=0))
    return out


_OFFSETS = finger_offsets()


def collision_orientations(obs: Observation, row: int, col: int, depth: float, clearance: float) -> np.ndarray:
    """Orientations 0..15 at pixel (row, col) whose fingers, lowered to ``depth`` below the surface,
    would land on something higher than ``clearance`` above their lowest point."""
    h = obs.height
    floor = max(float(h[row, col]) - depth, 0.0)
    hit = np.zeros(N_ORIENTATIONS, bool)
    for i, off in enumerate(_OFFSETS):
        rr = np.clip(row + off[:, 0], 0, h.shape[0] - 1)
        cc = np.clip(col + off[:, 1], 0, h.shape[1] - 1)
        hit[i] = hit[i + N_ORIENTATIONS // 2] = bool((h[rr, cc] > floor + clearance).any())
    return hit


@dataclass(frozen=True)
class PerObject:
    """Exploration by a grasp evaluator (e.g. the current GPN): called on an observation, its best
    grasp for each object as the target, best first (picklable, for collection workers)."""

    evaluator: GraspEvaluator

    def __call__(self, obs: Observation) -> list[GraspEstimate]:
        labels = [int(v) for v in np.unique(obs.seg) if v > 0]
        found = [self.evaluator.evaluate(Observation(obs.color, obs.height, obs.seg, target_label=k)) for k in labels]
        return sorted(found, key=lambda e: -e.score)


def per_object(evaluator: GraspEvaluator) -> PerObject:
    """``PerObject(evaluator)``."""
    return PerObject(evaluator)


def _proposals(obs: Observation, rng: np.random.Generator, config: CollectConfig, analytic: AnalyticGrasp,
               model: Callable[[Observation], list[GraspEstimate]] | None) -> list[tuple[int, int, int]]:
    labels = [int(v) for v in np.unique(obs.seg) if v > 0]
    n_analytic = int(round(config.trials * config.analytic))
    n_model = int(round(config.trials * config.model)) if model is not None else 0
    out: list[tuple[int, int, int]] = []
    for k in range(n_analytic):  # each object in turn as the target
        label = labels[k % len(labels)]
        est = analytic.evaluate(Observation(obs.color, obs.height, obs.seg, target_label=label))
        # half of them at the opposite-equivalent index, so both halves of the output learn
        out.append((est.row, est.col, est.angle_index + (N_ORIENTATIONS // 2) * int(rng.integers(2))))
    if n_model:
        out += [(e.row, e.col, e.angle_index) for e in model(obs)[:n_model]]
    rows, cols = np.nonzero(obs.seg > 0)
    while len(out) < config.trials and rows.size:
        j = int(rng.integers(rows.size))
        out.append((int(rows[j]), int(cols[j]), int(rng.integers(N_ORIENTATIONS))))
    return out


def collect_scene(world: World, index: int, seed: int, config: CollectConfig,
                  model: Callable[[Observation], list[GraspEstimate]] | None = None) -> dict[str, np.ndarray]:
    """Drop scene ``index``, try ``config.trials`` grasps from its settled snapshot, return the shard."""
    world.load(drop_scene(index, seed, config))
    snap = world.snapshot()
    obs = world.observe()
    rng = np.random.default_rng([seed, index, 1])
    analytic = AnalyticGrasp()
    recs: list[tuple[int, int, int, float, float, int]] = []  # row, col, i, label, weight, kind
    half = N_ORIENTATIONS // 2
    depth = world.config.grasp_depth
    for row, col, i in _proposals(obs, rng, config, analytic, model):
        label = int(obs.seg[row, col])
        if label == 0:
            continue
        world.restore(snap)
        world.target_index = label - 1  # success = the object under the grasp centre is lifted
        xy = world.workspace.pix_to_world((row + 0.5, col + 0.5))
        out = world.grasp(xy, i * math.pi / half, float(obs.height[row, col]))
        y = float(out.success)
        w = 2.0 if y > 0 else 1.0
        recs.append((row, col, i, y, w, KIND_EXECUTED))
        recs.append((row, col, (i + half) % N_ORIENTATIONS, y, w, KIND_MIRROR))
        for j in np.flatnonzero(collision_orientations(obs, row, col, depth, config.collision_clearance)):
            if j % half != i % half:
                recs.append((row, col, int(j), 0.0, 1.0, KIND_COLLISION))
    world.restore(snap)
    a = np.array(recs, dtype=float).reshape(-1, 6)
    return {"color": obs.color, "height": obs.height.astype(np.float32), "seg": obs.seg.astype(np.int16),
            "row": a[:, 0].astype(np.int16), "col": a[:, 1].astype(np.int16), "orientation": a[:, 2].astype(np.int8),
            "label": a[:, 3].astype(np.float32), "weight": a[:, 4].astype(np.float32), "kind": a[:, 5].astype(np.int8),
            "scene": np.array(index)}


SHARD_KEYS = ("color", "height", "seg", "row", "col", "orientation", "label", "weight", "kind", "scene")


def shard_path(folder: Path, index: int) -> Path:
    return folder / f"scene-{index:05d}.npz"


def write_shard(path: Path, shard: dict[str, np.ndarray]) -> None:
    """One scene's arrays, compressed, written atomically."""
    def save(tmp: Path) -> None:
        with open(tmp, "wb") as f:
            np.savez_compressed(f, **shard)

    atomic_write(path, save)


def read_shard(path: Path) -> dict[str, np.ndarray]:
    """A shard's arrays; ``DatasetError`` naming the file when it is corrupt or incomplete."""
    try:
        with np.load(path) as z:
            data = {k: z[k] for k in SHARD_KEYS}
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as e:
        raise DatasetError(f"{path}: corrupt or incomplete grasp shard ({type(e).__name__}: {e})") from None
    n = len(data["row"])
    if any(len(data[k]) != n for k in ("col", "orientation", "label", "weight", "kind")):
        raise DatasetError(f"{path}: label arrays of different lengths")
    return data


@dataclass(frozen=True)
class _Job:
    """What a collection worker needs (picklable): the seed, the settings, the exploring model."""

    seed: int
    config: CollectConfig
    sim: SimConfig | None
    model: Callable[[Observation], list[GraspEstimate]] | None


def _setup(job: _Job) -> tuple[_Job, World]:
    return job, World(job.sim) if job.sim is not None else World()


def _teardown(state: tuple[_Job, World]) -> None:
    state[1].close()


def _play(state: tuple[_Job, World], index: int) -> dict[str, np.ndarray]:
    job, world = state
    return collect_scene(world, index, job.seed, job.config, job.model)


def collect(folder: str | Path, scenes: int, seed: int = 0, config: CollectConfig | None = None,
            world: World | None = None, model: Callable[[Observation], list[GraspEstimate]] | None = None,
            progress: bool = True, workers: int = 1) -> dict:
    """Collect ``scenes`` shards into ``folder`` (resumable: complete shards are kept) and write
    ``manifest.json`` (counts and the config digest). A folder collected with another config is an
    error rather than a silent mix. With ``workers`` > 1 the scenes are played by that many processes
    (``more.infra.fanout``; a scene depends on its index and the seed only, so the shards are the same)
    and ``world`` only gives them its settings; ``model`` must then pickle (``PerObject`` does)."""
    config = config or CollectConfig()
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    check_manifest(out, config.digest(), seed)
    todo = [i for i in range(scenes) if not shard_path(out, i).is_file()]
    bar = tqdm(total=len(todo), desc="grasp scenes", unit="scene", disable=not progress, dynamic_ncols=True)
    try:
        if workers > 1:
            job = _Job(seed, config, world.config if world is not None else None, model)
            fan = Fanout("local", workers)
            with fan.map(_play, todo, _setup, (job,), _teardown, name=lambda i: f"scene {i}") as done:
                for index, shard in done:
                    write_shard(shard_path(out, index), shard)
                    bar.update()
        else:
            own = world is None
            world = world or World()
            try:
                for i in todo:
                    write_shard(shard_path(out, i), collect_scene(world, i, seed, config, model))
                    bar.update()
            finally:
                if own:
                    world.close()
    finally:
        bar.close()
    counts = {"scenes": 0, "executed": 0, "successes": 0, "labels": 0}
    for i in range(scenes):
        d = read_shard(shard_path(out, i))
        ex = d["kind"] == KIND_EXECUTED
        counts["scenes"] += 1
        counts["executed"] += int(ex.sum())
        counts["successes"] += int(d["label"][ex].sum())
        counts["labels"] += len(d["row"])
    manifest = {"seed": seed, "config": config.digest(), "settings": asdict(config), **counts}
    write_json(out / "manifest.json", manifest)
    return manifest


def iter_shards(folder: str | Path) -> Iterator[tuple[Path, dict[str, np.ndarray]]]:
    """Every shard of a dataset folder in scene order; ``DatasetError`` when there is none."""
    paths = sorted(Path(folder).glob("scene-*.npz"))
    if not paths:
        raise DatasetError(f"{folder}: no grasp shards (scene-*.npz)")
    for p in paths:
        yield p, read_shard(p)
