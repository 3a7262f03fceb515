"""Perception for the robot stage: RGB-D frame -> the blocks on the table, shape and planar pose.

1. The frame's point cloud (calibrated intrinsics and extrinsics) is binned into a top-down
   heightmap over the workspace plus a margin (``more.world.render.heightmap_from_rgbd``, highest
   point wins), so blocks overhanging the edge are seen whole.
2. Foreground = cells higher than ``min_height`` above the table; tops = higher than
   ``top_height`` (blocks are 4.5 cm tall; the camera sees the sides of blocks away from its axis).
3. Colour: each foreground cell takes the palette colour it is closest to once that colour is
   scaled by the best shading gain in ``gain`` (a top face renders at ~0.94 of its albedo, rounded
   tops darker towards their rim), or none when no colour is close (block sides, mixed edge cells).
   The target is the blue one (``more.world.blocks.TARGET_RGB``).
4. Each connected region of one colour is explained by known footprints: every shape at every
   ``yaw_step`` is correlated with a weight image (+1 on the region, 0 on colourless foreground,
   ``-outside_weight`` elsewhere); the best placement is refined to sub-mm and sub-degree by a pattern
   search on a 0.5 mm grid, its cells are taken out and the rest of the region is explained again.
   A region no single block covers (touching blocks of one colour) tries each shape's best placement
   first, ranked by how much of its outline lies on the region's outline, and keeps the set of blocks
   that explains the region best at ``block_cost`` per block.

Footprints are drawn with the project's one rasteriser (``more.world.heightmap.rasterise``), so the
fitted pose is the pose whose heightmap matches the observed one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

from more.world.arrangements import REST_Z, rest_z
from more.world.blocks import GENERATED_SHAPES, PALETTE, SHAPES, TARGET_RGB, BlockShape
from more.world.camera import Camera
from more.world.cases import Case, CaseObject
from more.world.footprints import footprint_distance
from more.world.frame import Frame
from more.world.heightmap import PlacedBlock, rasterise
from more.world.observation import Observation
from more.world.render import RGBD, heightmap_from_rgbd
from more.world.workspace import WORKSPACE, Workspace

SYMMETRY = {"cube": 4, "rect": 2, "half-cube": 2, "cylinder": 0, "triangle": 1, "concave": 1, "half-cylinder": 1}
"""Rotational symmetry order of each footprint (0: round); a yaw is defined modulo 2 pi / order."""
_FINE = 4  # refinement grid: this many cells per heightmap cell (0.5 mm)


@dataclass(frozen=True)
class PerceptionConfig:
    """Attributes (metres, radians, 0-255 colours, heightmap cells):
        margin: the perceived grid extends the workspace by this much on every side.
        min_height: foreground is higher than this above the table.
        top_height: a block's top is higher than this (blocks are 4.5 cm tall; lower foreground is
            the side of a block seen in perspective, which would widen its region).
        gain: range of a surface's rendered colour over its albedo (flat tops measured at 0.935 under
            the simulator's light, cylinder rims down to 0.75; calibrate on the real camera).
        max_color_distance: farther than this (RGB) from every gain-scaled palette colour = no colour.
        yaw_step: orientation step of the correlation search (the refinement goes below it).
        min_area: regions (and remainders) smaller than this many cells are ignored.
        outside_weight: penalty of a footprint cell that is not the region's.
        min_fit: a placement explaining less than this fraction of its footprint ends the region.
        single_fit: a region is one block when its best placement explains this fraction of its
            footprint and covers it (else alternatives are tried).
        peaks: best placements kept per shape; branch: how many of them are tried for a region's
            second block when it holds several (twice as many for its first); branch_levels: for how
            many blocks in a row (then the best is taken).
        block_cost: cells an explanation pays per block, so that one rect beats two cubes tiling it.
        edge_weight: the ranking weight of a footprint outline cell on the region's outline.
        shapes: the known block models.
    """

    margin: float = 0.06
    min_height: float = 0.02
    top_height: float = 0.035
    gain: tuple[float, float] = (0.6, 1.1)
    max_color_distance: float = 30.0
    yaw_step: float = math.radians(10.0)
    min_area: int = 100
    outside_weight: float = 1.0
    min_fit: float = 0.6
    single_fit: float = 0.85
    peaks: int = 3
    branch: int = 3
    branch_levels: int = 2
    block_cost: float = 40.0
    edge_weight: float = 1.0
    shapes: tuple[str, ...] = GENERATED_SHAPES

    def detect(self, frame: Frame, workspace: Workspace = WORKSPACE) -> list[Detection]:
        """The blocks seen in ``frame``, each explained by a library footprint (``perceive``)."""
        return perceive(frame, self, workspace)


@dataclass(frozen=True)
class Detection:
    """One perceived block: shape name, palette colour (0-255), planar pose (x, y metres, yaw radians,
    world), fit (the fraction of its footprint the observed region explains, <= 1) and, for an object
    perceived without the library (``more.robot.reconstruct``, ``scene.TrueShapes``), its geometry
    ``block`` (``shape`` is then its name)."""

    shape: str
    rgb: tuple[int, int, int]
    x: float
    y: float
    yaw: float
    fit: float
    block: BlockShape | None = None

    @property
    def geometry(self) -> BlockShape:
        """The perceived object's shape: ``block``, else the library's ``shape``."""
        return self.block if self.block is not None else SHAPES[self.shape]

    @property
    def is_target(self) -> bool:
        return tuple(self.rgb) == tuple(TARGET_RGB)


def perceive(frame: Frame, config: PerceptionConfig = PerceptionConfig(),
             workspace: Workspace = WORKSPACE) -> list[Detection]:
    """The blocks seen in ``frame`` (module docstring), in no particular order."""
    grid = _grid(workspace, config.margin)
    obs = frame_heightmap(frame, grid)
    labels = color_labels(obs, config)
    out: list[Detection] = []
    for k in np.unique(labels[labels >= 0]):
        n, comp, stats, _ = cv2.connectedComponentsWithStats((labels == k).astype(np.uint8), connectivity=4)
        for j in range(1, n):
            if stats[j, cv2.CC_STAT_AREA] >= config.min_area:
                out += _explain(comp == j, labels, grid, PALETTE[int(k)], config)
    return out


def frame_heightmap(frame: Frame, grid: Workspace) -> Observation:
    """Colour and height over ``grid`` from the frame's point cloud (labels all 0)."""
    cam = Camera.from_pose(frame.intrinsics, frame.world_from_camera, near=0.01, far=10.0)
    depth = np.where(frame.depth > 0, frame.depth, cam.far).astype(np.float32)  # no return: far below
    rgbd = RGBD(frame.rgb, depth, np.zeros(depth.shape, np.int32), cam)
    return heightmap_from_rgbd(rgbd, grid)


def color_labels(obs: Observation, config: PerceptionConfig = PerceptionConfig()) -> np.ndarray:
    """``[H, W]`` int: the palette index of each top cell, -2 for other foreground (no palette colour
    near, or lower than a top: a block's side), -1 for background."""
    fg = obs.height > config.min_height
    palette = np.asarray(PALETTE, np.float32)
    colors = obs.color[fg].astype(np.float32)
    dot = colors @ palette.T
    norm2 = (palette ** 2).sum(1)
    g = np.clip(dot / norm2, *config.gain)
    d2 = (colors ** 2).sum(1, keepdims=True) - 2 * g * dot + g ** 2 * norm2
    best = d2.argmin(1)
    best[d2[np.arange(len(best)), best] > config.max_color_distance ** 2] = -2
    out = np.full(obs.height.shape, -1, np.int32)
    out[fg] = best
    out[fg & (obs.height < config.top_height) & (out >= 0)] = -2  # a side seen in perspective, not a top
    return out


def to_case(detections: list[Detection], name: str) -> Case:
    """The planning world's case: the target (blue) first, then the others nearest the target first
    (footprint distance), upright at rest (a perceived object of its own geometry keeps it).

    The order sets each block's label, hence its grey level in the PPN's mask input (50, 60, ... by
    label) and the order the push sampler visits blocks in. The generated arrangements the PPN learns
    from list the target's neighbours first; nearest-first keeps the belief's masks like those.
    """
    objs = [CaseObject(d.shape, tuple(c / 255 for c in d.rgb), (d.x, d.y, rest_z(d.geometry.height)),
                       (0.0, 0.0, d.yaw), d.block) for d in detections]
    targets = [k for k, d in enumerate(detections) if d.is_target]
    if targets:
        t = objs[targets[0]]
        rest = sorted((o for k, o in enumerate(objs) if k != targets[0]),
                      key=lambda o: (round(footprint_distance(o, t), 4), o.position[0], o.position[1]))
        objs = [t, *rest]
    return Case(tuple(objs), name=name)


def yaw_error(shape: str, a: float, b: float) -> float:
    """Smallest angle between yaws ``a`` and ``b`` of ``shape`` modulo its symmetry, radians (NaN: round)."""
    order = SYMMETRY.get(shape, 1)
    if order == 0:
        return math.nan
    period = 2 * math.pi / order
    d = (a - b) % period
    return min(d, period - d)


# --- fitting --------------------------------------------------------------------------------------
def _grid(workspace: Workspace, margin: float) -> Workspace:
    (x0, x1), (y0, y1), z = workspace.bounds
    m = round(margin / workspace.pix_size) * workspace.pix_size
    return Workspace(((x0 - m, x1 + m), (y0 - m, y1 + m), z), workspace.pix_size)


def _footprint(shape: str, x: float, y: float, yaw: float, grid: Workspace) -> np.ndarray:
    """``[H, W]`` bool cells of ``shape`` at (x, y, yaw) on ``grid``, drawn as the heightmap draws it."""
    c, s = math.cos(yaw), math.sin(yaw)
    rot = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    block = PlacedBlock(SHAPES[shape], 1, np.array([x, y, REST_Z]), rot, (255, 255, 255))
    return rasterise([block], workspace=grid).seg > 0


@lru_cache(maxsize=512)
def _template(shape: str, yaw_index: int, step: float, pix: float) -> np.ndarray:
    """float32 kernel of ``shape`` at yaw ``yaw_index * step`` with the block's origin at its centre cell."""
    radius = math.ceil(np.hypot(*SHAPES[shape].half_extents[:2]) / pix) + 1
    size = 2 * radius + 1
    # the cell (radius, radius) of this local grid has its centre at the origin
    local = Workspace(((-(radius + 0.5) * pix, (radius + 0.5) * pix),) * 2 + ((-1.0, 1.0),), pix)
    return _footprint(shape, 0.0, 0.0, yaw_index * step, local).astype(np.float32).reshape(size, size)


def _yaws(shape: str, step: float) -> range:
    order = SYMMETRY[shape]
    return range(1) if order == 0 else range(max(1, round(2 * math.pi / order / step)))


def _explain(region: np.ndarray, labels: np.ndarray, grid: Workspace, rgb: tuple[int, int, int],
             cfg: PerceptionConfig) -> list[Detection]:
    """Footprint placements explaining one colour region (module docstring, step 4)."""
    pix = grid.pix_size
    weight = np.where(region, 1.0, np.where(labels == -2, 0.0, -cfg.outside_weight)).astype(np.float32)
    radius = math.ceil(max(np.hypot(*SHAPES[s].half_extents[:2]) for s in cfg.shapes) / pix) + 1
    rows, cols = np.nonzero(region)
    r0, c0 = int(rows.min()) - radius, int(cols.min()) - radius
    r1, c1 = int(rows.max()) + radius + 1, int(cols.max()) + radius + 1
    x0, y0 = grid.bounds[0][0] + r0 * pix, grid.bounds[1][0] + c0 * pix
    sub = Workspace(((x0, x0 + (r1 - r0) * pix), (y0, y0 + (c1 - c0) * pix), grid.bounds[2]), pix)
    crop = _crop(weight, r0, r1, c0, c1, -cfg.outside_weight)
    inside = _crop(region, r0, r1, c0, c1, False)
    _, placed = _decompose(crop, inside, sub, cfg, cfg.branch_levels)
    return [Detection(shape, tuple(int(v) for v in rgb), x, y, _wrap(shape, yaw), fit)
            for shape, x, y, yaw, fit in placed]


def _decompose(crop: np.ndarray, inside: np.ndarray, sub: Workspace, cfg: PerceptionConfig,
               levels: int) -> tuple[float, list[tuple[str, float, float, float, float]]]:
    """Best set of placements on the weight image ``crop`` (grid ``sub``) covering the region cells
    ``inside``: (total weight explained minus region cells left over, placements). While ``levels``
    remain and the region holds more than one block, each shape's best placement is tried in turn
    (a greedy first pick of the biggest block can split two touching blocks of one colour wrongly)."""
    left = int(inside.sum())
    if left < cfg.min_area:
        return -float(left), []
    cands = _candidates(crop, inside, sub, cfg, edges=False)
    if not cands:
        return -float(left), []  # what is left is no known block: an edge, a speck
    top_score, *_, top_area = cands[0]
    single = top_score >= cfg.single_fit * top_area and left <= 1.25 * top_area
    if not single and levels > 0:
        cands = _candidates(crop, inside, sub, cfg, edges=True) or cands
    outcome = None
    tries = 1 if single or levels <= 0 else cfg.branch * (levels if levels > 1 else 1)
    for _, shape, yaw, (r, c), _ in cands[:tries]:
        xy = sub.pix_to_world((r + 0.5, c + 0.5))
        x, y, yaw, fit, value = _refine(shape, float(xy[0]), float(xy[1]), yaw, crop, sub)
        taken = _footprint(shape, x, y, yaw, sub)
        rest_crop = crop.copy()
        rest_crop[taken] = -cfg.outside_weight  # explained: the next block must not overlap it
        # the observed region is about half a cell wider all round than a footprint as drawn (a cell
        # holds a top point if the top covers any of it): its rim is explained by the block too
        rim = cv2.dilate(taken.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        rest_value, rest = _decompose(rest_crop, inside & ~rim, sub, cfg, levels - 1)
        total = value - cfg.block_cost + rest_value
        if outcome is None or total > outcome[0]:
            outcome = (total, [(shape, x, y, yaw, fit), *rest])
    return outcome


def _candidates(crop: np.ndarray, inside: np.ndarray, sub: Workspace, cfg: PerceptionConfig,
                edges: bool) -> list[tuple[float, str, float, tuple[int, int], float]]:
    """Placements (score, shape, yaw, cell, footprint cells) whose weight reaches ``min_fit`` of their
    footprint: up to ``peaks`` per shape, every shape's best first, then by score. With ``edges`` they
    are ranked by score plus ``edge_weight`` per outline cell on the region's outline: inside a region
    of several blocks a block fits equally well anywhere along a plateau, but only in its true place
    do its sides lie on the region's sides."""
    pix = sub.pix_size
    left = int(inside.sum())
    kernel = np.ones((3, 3), np.uint8)
    if edges:
        region = inside.astype(np.uint8)
        outline = cv2.dilate(region - cv2.erode(region, kernel), kernel).astype(np.float32)
    cands = []
    for shape in cfg.shapes:
        footprint = float(_template(shape, 0, cfg.yaw_step, pix).sum())
        if footprint > 1.3 * left and left < 1.3 * _largest(cfg, pix):
            continue  # cannot be this block: it is bigger than the whole region
        cover, rank = [], []
        for i in _yaws(shape, cfg.yaw_step):
            t = _template(shape, i, cfg.yaw_step, pix)
            cover.append(cv2.filter2D(crop, cv2.CV_32F, t, borderType=cv2.BORDER_CONSTANT))
            if edges:
                ring = t - cv2.erode(t, kernel)
                rank.append(cover[-1] + cfg.edge_weight * cv2.filter2D(outline, cv2.CV_32F, ring,
                                                                        borderType=cv2.BORDER_CONSTANT))
        cover_maps = np.stack(cover)
        rank_maps = np.stack(rank) if edges else cover_maps
        best, yaw_of = rank_maps.max(0), rank_maps.argmax(0)
        best[~inside] = -np.inf  # the block's origin lies on the region
        for r, c in _peaks(best, -np.inf, cfg.peaks):
            score = float(cover_maps[yaw_of[r, c], r, c])
            if score >= cfg.min_fit * footprint:
                cands.append((float(best[r, c]), shape, int(yaw_of[r, c]) * cfg.yaw_step, (r, c), footprint))
    cands.sort(key=lambda c: -c[0])
    firsts = [c for k, c in enumerate(cands) if all(d[1] != c[1] for d in cands[:k])]
    return firsts + [c for c in cands if not any(c is f for f in firsts)]


def _refine(shape: str, x: float, y: float, yaw: float, crop: np.ndarray,
            sub: Workspace) -> tuple[float, float, float, float, float]:
    """Pattern search of (x, y, yaw) maximising the footprint's weight on a grid ``_FINE`` times finer
    than ``sub``; returns the pose, the explained fraction of the footprint and its weight in cells."""
    pix = sub.pix_size
    fine = np.repeat(np.repeat(crop, _FINE, 0), _FINE, 1)
    grid = Workspace(sub.bounds, pix / _FINE)

    def value(pose: np.ndarray) -> tuple[float, int]:
        cells = _footprint(shape, *pose, grid)
        n = int(cells.sum())
        return (float(fine[cells].sum()), n) if n else (-math.inf, 1)

    pose = np.array([x, y, yaw])
    best, n = value(pose)
    turn = 0.0 if SYMMETRY[shape] == 0 else math.radians(4.0)
    steps = np.array([pix, pix, turn])
    for _ in range(5):
        improved = True
        while improved:
            improved = False
            for axis in range(3):
                if steps[axis] == 0:
                    continue
                for sign in (1.0, -1.0):
                    trial = pose.copy()
                    trial[axis] += sign * steps[axis]
                    v, m = value(trial)
                    if v > best:
                        pose, best, n, improved = trial, v, m, True
                        break
        steps /= 2
    return float(pose[0]), float(pose[1]), float(pose[2]), best / n, best / _FINE ** 2


def _peaks(score: np.ndarray, floor: float, n: int) -> list[tuple[int, int]]:
    """Up to ``n`` best cells of ``score`` at least ``floor``, each 5 cells from the ones before (a
    block inside a bigger region scores equally along a plateau: its ends are the candidates)."""
    order = np.argsort(score, axis=None)[::-1]
    out: list[tuple[int, int]] = []
    for flat in order[: 50 * n]:
        r, c = divmod(int(flat), score.shape[1])
        if score[r, c] < floor:
            break
        if all(abs(r - a) + abs(c - b) > 5 for a, b in out):
            out.append((r, c))
            if len(out) == n:
                break
    return out


def _crop(image: np.ndarray, r0: int, r1: int, c0: int, c1: int, fill) -> np.ndarray:
    out = np.full((r1 - r0, c1 - c0), fill, image.dtype)
    h, w = image.shape
    a0, a1, b0, b1 = max(r0, 0), min(r1, h), max(c0, 0), min(c1, w)
    out[a0 - r0:a1 - r0, b0 - c0:b1 - c0] = image[a0:a1, b0:b1]
    return out


def _largest(cfg: PerceptionConfig, pix: float) -> float:
    return max(float(_template(s, 0, cfg.yaw_step, pix).sum()) for s in cfg.shapes)


def _wrap(shape: str, yaw: float) -> float:
    order = SYMMETRY.get(shape, 1)
    if order == 0:
        return 0.0
    period = 2 * math.pi / order
    return float((yaw + math.pi) % (2 * math.pi) - math.pi) if order == 1 else float(yaw % period)


__all__ = ["PerceptionConfig", "Detection", "perceive", "frame_heightmap", "color_labels", "to_case", "yaw_error",
           "SYMMETRY"]
