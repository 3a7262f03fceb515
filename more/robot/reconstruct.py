"""Perception without a footprint library: every object of an RGB-D frame rebuilt as a prism.

The library perception (``more.robot.perception``) explains each colour region by the six known
footprints; this one measures each region's own footprint and height, so the planner can plan on
objects it has never seen.

0. Level: the bare table's points (within 6 mm of it) are fitted by a plane and the calibrated camera
   is turned about its centre and raised until that plane is level at the table's height. This takes
   out the calibration's tilt (0.1 deg is 1.2 mm at the table, half the pose error) and height
   offset; its pan and lateral offset remain (~1 mm).
1. Regions: the heightmap (``perception.frame_heightmap``, 2 mm cells, highest point wins) labelled
   by palette colour (``perception.color_labels``, ``min_height`` / ``top_height`` low enough for 3 cm
   objects). A cell whose 3x3-median height is more than ``depth_edge`` below a 4-neighbour of its
   colour is a depth edge; the regions are the 4-connected components of one colour without those
   cells (each edge cell then joins its neighbouring region nearest in height), at least ``min_area``.
   **Touching objects of one colour** whose heights differ by less than ``depth_edge`` are one region,
   hence ONE reconstructed object: their union, 2-3 parts if not convex. A gap of about a cell
   between them splits them (the simulator's collision margins hold flush blocks ~1.5 mm apart: one
   object mostly, two now and then). Objects of one colour at different heights come apart.
2. Height: the median height of the frame's points (not of the cells' maxima, biased ~2.5 mm up by
   the depth noise) on the region eroded by ``erode`` cells: the top above the table (a simulated
   mesh block rests ~1 mm above it, so reads ~1 mm over its prism's height).
3. Top outline, from the points rather than the cells (a cell holds the top if any top point falls
   in it, which grows a region by up to a cell per side): on a grid ``fine`` times finer, the density
   of the region's top points (its colour, within ``top_band`` of its height, Gaussian ``smooth``)
   above ``top_fraction`` of that density inside the top; holes filled, largest component.
   - solidity (area / hull area) >= ``convex_solidity``: one part, the convex hull.
   - else the mask is cut by a straight line through one of its deepest concave vertices (depth
     >= ``min_defect``) along the principal axes, the min-area-rect axes or the outline's edges at
     that vertex; the cut whose pieces are most convex (least hull area beyond their own, plus
     ``part_cost`` of the area per extra part) wins; the least convex piece is cut again, up to
     ``max_parts``. A part is its piece's hull clipped to its cuts' half-planes: parts share the cut
     lines, so they touch and do not overlap.
   - each hull is simplified (``cv2.approxPolyDP``, a subset of its vertices: still convex) to at most
     ``max_vertices``.
4. Pose: origin at the footprint's area centroid (world x, y), yaw 0, z = height / 2; ``fit`` is the
   top's solidity. One ``Detection`` per object, ``shape`` ``rec-<k>`` (k: output index; sorted by
   palette index, then centroid x, y) and the prism (``blocks.custom_shape``) in ``block``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import cv2
import numpy as np

from more.robot.perception import Detection, _grid, color_labels, frame_heightmap
from more.world.blocks import PALETTE, custom_shape, outline_of
from more.world.camera import Camera
from more.world.frame import Frame
from more.world.observation import Observation
from more.world.render import RGBD, pointcloud
from more.world.workspace import WORKSPACE, Workspace


@dataclass(frozen=True)
class ReconstructionConfig:
    """Attributes (metres, 0-255 colours, heightmap cells; module docstring for the steps):
        margin: the grid extends the workspace by this much on every side.
        level: level the camera on the bare table first (step 0).
        min_height: foreground is higher than this (noisy depth lifts bare table cells to ~8 mm).
        top_height: colour is read only above this (lower foreground: a side seen in perspective).
        gain, max_color_distance: colour matching, as ``perception.PerceptionConfig``.
        depth_edge: a 4-neighbour step of more than this separates two regions of one colour.
        min_area: smaller components are ignored (60 cells = 2.4 cm^2, a 1.75 cm disc; a side seen
            past an edge is a strip under ~4 cells wide).
        erode: cells of the region's rim left out of its height.
        top_band: a top point is within this of the object's height (depth noise: 3 mm).
        fine, smooth, top_fraction: outline grid (cells per heightmap cell), the Gaussian sigma of the
            point densities on it, and the share of the top's density an outline cell needs.
        convex_solidity: a top at least this solid (area / hull area) is one convex part.
        min_defect: a concave vertex shallower than this (distance to the hull) is never cut at.
        part_cost: a cut is charged this fraction of the cut piece's area per extra part.
        max_parts, max_vertices: at most this many convex parts per object, vertices per part.
    """

    margin: float = 0.06
    level: bool = True
    min_height: float = 0.012
    top_height: float = 0.015
    gain: tuple[float, float] = (0.6, 1.1)
    max_color_distance: float = 30.0
    depth_edge: float = 0.008
    min_area: int = 60
    erode: int = 2
    top_band: float = 0.007
    fine: int = 4
    smooth: float = 0.001
    top_fraction: float = 0.6
    convex_solidity: float = 0.92
    min_defect: float = 0.002
    part_cost: float = 0.02
    max_parts: int = 3
    max_vertices: int = 16

    def detect(self, frame: Frame, workspace: Workspace = WORKSPACE) -> list[Detection]:
        """``reconstruct(frame, self, workspace)``."""
        return reconstruct(frame, self, workspace)


def reconstruct(frame: Frame, config: ReconstructionConfig = ReconstructionConfig(),
                workspace: Workspace = WORKSPACE) -> list[Detection]:
    """Every object seen in ``frame``, rebuilt from it alone (module docstring)."""
    cfg, grid = config, _grid(workspace, config.margin)
    points, colors = _points(frame)
    if cfg.level:
        frame, points = _level(frame, points, grid)
    obs = frame_heightmap(frame, grid)
    labels = color_labels(obs, cfg)
    cloud = _Cloud(points, colors, grid, cfg)
    found = []
    for k, region in _regions(labels, obs.height, cfg):
        h = cloud.height(region, cfg.erode)
        made = _outline(cloud.top(region, k, h, cfg), cfg) if np.isfinite(h) else None
        if made is not None:
            parts, (x, y), solidity = made
            found.append((k, x, y, h, parts, solidity))
    found.sort(key=lambda t: (t[0], round(t[1], 4), round(t[2], 4)))
    return [Detection(f"rec-{i}", tuple(int(v) for v in PALETTE[k]), float(x), float(y), 0.0, float(solidity),
                      block=custom_shape(f"rec-{i}", parts, h))
            for i, (k, x, y, h, parts, solidity) in enumerate(found)]


def _regions(labels: np.ndarray, height: np.ndarray, cfg: ReconstructionConfig) -> list[tuple[int, np.ndarray]]:
    """(palette index, ``[H, W]`` bool) of each region (module docstring, step 1)."""
    smooth = cv2.medianBlur(height.astype(np.float32), 3)
    shifts = [(shift, axis) for axis in (0, 1) for shift in (1, -1)]
    edge = np.zeros(labels.shape, bool)
    for shift, axis in shifts:
        edge |= (np.roll(labels, shift, axis) == labels) & (np.roll(smooth, shift, axis) - smooth > cfg.depth_edge)
    out = []
    for k in np.unique(labels[labels >= 0]):
        colour = labels == k
        n, comp = cv2.connectedComponents((colour & ~edge).astype(np.uint8), connectivity=4)
        for _ in range(2):  # edge cells join the neighbouring region nearest in height
            pending, best, gap = colour & (comp == 0), np.zeros_like(comp), np.full(comp.shape, np.inf, np.float32)
            for shift, axis in shifts:
                nb, d = np.roll(comp, shift, axis), np.abs(np.roll(smooth, shift, axis) - smooth)
                better = pending & (nb > 0) & (d < gap)
                best[better], gap[better] = nb[better], d[better]
            comp[pending] = best[pending]
        out += [(int(k), comp == j) for j in range(1, n) if (comp == j).sum() >= cfg.min_area]
    return out


def _points(frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """World points (``[N, 3]``, as calibrated; no return: 10 m away, far below the table) and colours."""
    cam = Camera.from_pose(frame.intrinsics, frame.world_from_camera, near=0.01, far=10.0)
    depth = np.where(frame.depth > 0, frame.depth, cam.far).astype(np.float32)
    points, colors, _ = pointcloud(RGBD(frame.rgb, depth, np.zeros(depth.shape, np.int32), cam))
    return points, colors


def _level(frame: Frame, points: np.ndarray, grid: Workspace) -> tuple[Frame, np.ndarray]:
    """The frame with its camera turned about its centre and raised so that the bare table's plane
    (points within 6 mm of it over ``grid``, least squares twice) is level at ``grid.table_z``."""
    t = frame.world_from_camera[:3, 3]
    (x0, x1), (y0, y1), (z0, _) = grid.bounds  # z0: the table
    table = points[::8]  # plenty
    table = table[(np.abs(table[:, 2] - z0) < 0.006) & (table[:, 0] >= x0) & (table[:, 0] < x1)
                  & (table[:, 1] >= y0) & (table[:, 1] < y1)]
    if len(table) < 500:
        return frame, points
    for _ in range(2):
        a = np.column_stack([table[:, :2] - t[:2], np.ones(len(table))])
        coef = np.linalg.lstsq(a, table[:, 2], rcond=None)[0]
        table = table[np.abs(table[:, 2] - a @ coef) < 0.004]
    normal = np.array([-coef[0], -coef[1], 1.0]) / math.hypot(coef[0], coef[1], 1.0)
    axis = np.cross(normal, (0.0, 0.0, 1.0))
    sin = float(np.linalg.norm(axis))
    rot, _ = cv2.Rodrigues(axis / max(sin, 1e-12) * math.asin(min(sin, 1.0)))
    pose = frame.world_from_camera.copy()
    pose[:3, :3] = rot @ pose[:3, :3]
    pose[2, 3] += z0 - coef[2]  # the plane under the camera centre, once level, is at table_z
    moved = (points - t) @ rot.T + pose[:3, 3]
    return dataclasses.replace(frame, world_from_camera=pose), moved


class _Cloud:
    """The frame's points over the grid: cell, height above the table, palette label (as ``color_labels``)."""

    def __init__(self, points: np.ndarray, colors: np.ndarray, grid: Workspace, cfg: ReconstructionConfig):
        h, w = grid.shape
        rc = grid.world_to_pix(points[:, :2])
        keep = (rc[:, 0] >= 0) & (rc[:, 0] < h) & (rc[:, 1] >= 0) & (rc[:, 1] < w) & (points[:, 2] > -1.0)
        self.grid, self.rc, self.xy = grid, rc[keep], points[keep, :2]
        self.z = (points[keep, 2] - grid.table_z).astype(np.float32)
        n = int(keep.sum())
        pseudo = Observation(colors[keep].reshape(n, 1, 3), self.z.reshape(n, 1), np.zeros((n, 1), np.int32))
        self.label = color_labels(pseudo, cfg)[:, 0]

    def height(self, region: np.ndarray, erode: int) -> float:
        """Median height of the points on ``region`` eroded by ``erode`` cells (all of it if too small)."""
        inner = cv2.erode(region.astype(np.uint8), np.ones((2 * erode + 1,) * 2, np.uint8)).astype(bool)
        on = (inner if inner.sum() >= 4 else region)[self.rc[:, 0], self.rc[:, 1]]
        return float(np.median(self.z[on])) if on.any() else math.nan

    def top(self, region: np.ndarray, k: int, h: float, cfg: ReconstructionConfig):
        """Fine bool mask where the density (Gaussian, ``smooth``) of the region's top points (colour
        ``k``, within ``top_band`` of ``h``, on the region grown by a cell) exceeds ``top_fraction`` of
        its value where they are all the points there are; the mask's corner's world (x, y); its cell."""
        rows, cols = np.nonzero(region)
        pad, grid = 3, self.grid
        r0, c0, r1, c1 = rows.min() - pad, cols.min() - pad, rows.max() + pad + 1, cols.max() + pad + 1
        near = cv2.dilate(region.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
        inside = (self.rc[:, 0] >= r0) & (self.rc[:, 0] < r1) & (self.rc[:, 1] >= c0) & (self.rc[:, 1] < c1)
        origin = grid.pix_to_world((r0, c0))
        fpix, shape = grid.pix_size / cfg.fine, ((r1 - r0) * cfg.fine, (c1 - c0) * cfg.fine)
        fine = np.clip(((self.xy[inside] - origin) / fpix).astype(int), 0, np.array(shape) - 1)
        flat = fine[:, 0] * shape[1] + fine[:, 1]
        rc = self.rc[inside]
        ours = ((self.label[inside] == k) & (np.abs(self.z[inside] - h) <= cfg.top_band) & near[rc[:, 0], rc[:, 1]])
        sigma = cfg.smooth / fpix
        count = [cv2.GaussianBlur(np.bincount(flat[m], minlength=shape[0] * shape[1]).reshape(shape).astype(
            np.float32), (0, 0), sigma) for m in (np.ones(len(flat), bool), ours)]
        full = count[1][count[1] > 0.9 * count[0]]  # the top's own density, where it is all there is
        return count[1] > cfg.top_fraction * max(float(np.median(full)) if len(full) else 0.0, 0.05), origin, fpix


def _outline(top: tuple[np.ndarray, np.ndarray, float], cfg: ReconstructionConfig):
    """(convex CCW parts relative to the centroid, world centroid (x, y), solidity) of a fine top mask
    (with its corner's world (x, y) and cell size), or None when too little is left of it."""
    fine, origin, fpix = top
    mask = _solid(fine)
    if mask is None or mask.sum() * fpix ** 2 < cfg.min_area * (cfg.fine * fpix) ** 2 / 2:
        return None
    solidity = mask.sum() / max(_area(_hull(mask)), 1.0)
    pieces = _pieces(mask, cfg, fpix) if solidity < cfg.convex_solidity else [(mask, [])]
    polys = []
    for piece, planes in pieces:
        poly = _simplify(_hull(piece), cfg.max_vertices - len(planes))
        for plane in planes:
            poly = _clip(poly, *plane)
        if len(poly) >= 3 and _area(poly) > 0:
            polys.append(poly)
    if len(polys) > 1:
        try:
            outline_of([tuple(map(tuple, q * fpix)) for q in polys])
        except ValueError:  # the parts came apart (a sliver dropped between them): one hull instead
            polys = [_simplify(_hull(mask), cfg.max_vertices)]
    if not polys:
        return None
    world = [origin + fpix * p for p in polys]  # fine (row, col) corner coordinates -> world metres
    areas = np.array([_area(p) for p in world])
    centre = sum(a * _centroid(p) for a, p in zip(areas, world, strict=True)) / areas.sum()
    parts = [tuple((float(x), float(y)) for x, y in p - centre) for p in world]
    return parts, (float(centre[0]), float(centre[1])), float(min(solidity, 1.0))


def _solid(mask: np.ndarray) -> np.ndarray | None:
    """The largest 4-connected component of ``mask`` with its holes filled (uint8), or None."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    filled = cv2.drawContours(np.zeros(mask.shape, np.uint8), contours, -1, 1, thickness=cv2.FILLED)
    n, comp, stats, _ = cv2.connectedComponentsWithStats(filled, connectivity=4)
    return (comp == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8) if n > 1 else None


def _hull(mask: np.ndarray) -> np.ndarray:
    """Convex hull of the mask's pixel squares, CCW in (x = row, y = col) corner coordinates."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    pts = np.concatenate([c[:, 0, ::-1] for c in contours]).astype(np.float32)  # (row, col)
    corners = (pts[:, None, :] + np.array([[0, 0], [0, 1], [1, 0], [1, 1]], np.float32)).reshape(-1, 2)
    hull = cv2.convexHull(corners)[:, 0, :].astype(np.float64)
    return hull if _signed_area(hull) > 0 else hull[::-1]


def _nonconvexity(mask: np.ndarray) -> float:
    return _area(_hull(mask)) - float(mask.sum())


def _signed_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _area(poly: np.ndarray) -> float:
    return abs(_signed_area(poly))


def _centroid(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    return np.array([((x + xn) * cross).sum(), ((y + yn) * cross).sum()]) / (3 * cross.sum())


def _simplify(poly: np.ndarray, max_vertices: int) -> np.ndarray:
    """The convex ``poly`` with at most ``max_vertices`` of its own vertices (``approxPolyDP``, the
    smallest tolerance that is enough)."""
    out, eps = poly, 0.25
    while len(out) > max(max_vertices, 3):
        out = cv2.approxPolyDP(poly.astype(np.float32).reshape(-1, 1, 2), eps, True)[:, 0, :].astype(np.float64)
        eps *= 1.25
    return out if _signed_area(out) > 0 else out[::-1]


def _clip(poly: np.ndarray, point: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The part of the convex ``poly`` where ``(q - point) . normal >= 0`` (order kept)."""
    side, out = (poly - point) @ normal, []
    for i, j in zip(range(len(poly)), [*range(1, len(poly)), 0], strict=True):
        if side[i] >= 0:
            out.append(poly[i])
        if (side[i] >= 0) != (side[j] >= 0):
            t = side[i] / (side[i] - side[j])
            out.append(poly[i] + t * (poly[j] - poly[i]))
    return np.array(out) if out else np.zeros((0, 2))


def _pieces(mask: np.ndarray, cfg: ReconstructionConfig, fpix: float) -> list[tuple[np.ndarray, list]]:
    """Split ``mask`` into up to ``max_parts`` nearly convex pieces, each with the half-planes
    ``(point, normal)`` (fine (row, col) corner coordinates) of the cuts that made it."""
    pieces = [(mask, [])]
    while len(pieces) < cfg.max_parts:
        worst = max(range(len(pieces)), key=lambda i: _nonconvexity(pieces[i][0]))
        piece, planes = pieces[worst]
        if len(pieces) > 1 and piece.sum() / max(_area(_hull(piece)), 1.0) >= cfg.convex_solidity:
            break
        cut = _best_cut(piece, cfg, fpix, cfg.max_parts - len(pieces) + 1)
        if cut is None:
            break
        pieces[worst:worst + 1] = [(m, planes + [plane]) for m, plane in cut]
    return pieces


def _best_cut(mask: np.ndarray, cfg: ReconstructionConfig, fpix: float, most: int):
    """The straight cut of ``mask`` into 2 to ``most`` pieces that leaves them most convex (module
    docstring), as [(piece mask, half-plane)], or None when no cut improves on the uncut mask."""
    area, best, best_score = float(mask.sum()), None, _nonconvexity(mask) - 1e-9
    contour = max(cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)[0], key=len)
    poly = cv2.approxPolyDP(contour, 1.5, True)[:, 0, ::-1].astype(np.float32)  # (row, col)
    hull = cv2.convexHull(poly)
    # a concave vertex lies inside the hull: its signed distance to it is its depth
    depth = np.array([cv2.pointPolygonTest(hull, (float(r), float(c)), True) for r, c in poly])
    pts = np.argwhere(mask).astype(np.float64) + 0.5
    a = math.radians(cv2.minAreaRect(poly)[2])
    axes = [*np.linalg.eigh(np.cov(pts.T))[1].T, np.array([math.cos(a), math.sin(a)]),
            np.array([-math.sin(a), math.cos(a)])]
    rows, cols = np.mgrid[0:mask.shape[0], 0:mask.shape[1]] + 0.5
    for i in [int(i) for i in np.argsort(-depth) if depth[i] >= cfg.min_defect / fpix][:4]:
        p, tried = poly[i].astype(np.float64), []
        edges = [poly[j] - p for j in (i - 1, (i + 1) % len(poly))]
        for u in axes + [e / np.linalg.norm(e) for e in edges if np.linalg.norm(e) > 0]:
            if any(abs(u[0] * v[1] - u[1] * v[0]) < 0.05 for v in tried):
                continue
            tried.append(u)
            normal = np.array([-u[1], u[0]])
            side = (rows - p[0]) * normal[0] + (cols - p[1]) * normal[1] >= 0
            out = []
            for sign, half in ((1.0, side), (-1.0, ~side)):
                n, comp, stats, _ = cv2.connectedComponentsWithStats((mask.astype(bool) & half).astype(np.uint8),
                                                                     connectivity=4)
                out += [((comp == k).astype(np.uint8), (p, sign * normal)) for k in range(1, n)
                        if stats[k, cv2.CC_STAT_AREA] >= 0.03 * area]  # slivers are left out
            score = sum(_nonconvexity(m) for m, _ in out) + cfg.part_cost * area * (len(out) - 1)
            if 2 <= len(out) <= most and score < best_score:
                best, best_score = out, score
    return best


__all__ = ["ReconstructionConfig", "reconstruct"]
