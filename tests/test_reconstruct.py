"""Library-free reconstruction (``more.robot.reconstruct``) on real frames of the simulated reality
(default perturbation: noisy camera, miscalibrated, blocks resized), scored against the hidden truth."""

from __future__ import annotations

import dataclasses
import math

import cv2
import numpy as np
import pandas as pd
import pytest

from more.robot.perception import Detection, to_case
from more.robot.reconstruct import ReconstructionConfig, reconstruct
from more.robot.sim_real import Perturbation, SimRealRobot
from more.world.blocks import GENERATED_SHAPES, PALETTE, SHAPES, TARGET_RGB, BlockShape, custom_shape
from more.world.cases import Case, CaseObject
from more.world.footprints import centroid, iou, parts_at
from more.world.world import World

RGB = [tuple(c / 255 for c in col) for col in PALETTE]


def footprint_iou(a: BlockShape, pose_a, b: BlockShape, pose_b) -> float:
    """IoU of two shapes' footprints, each at its (x, y, yaw)."""
    return iou(parts_at(a, *pose_a), parts_at(b, *pose_b))


def pose_error(a: BlockShape, pose_a, b: BlockShape, pose_b) -> float:
    """Distance of two posed footprints' area centroids, metres."""
    return float(np.linalg.norm(centroid(parts_at(a, *pose_a)) - centroid(parts_at(b, *pose_b))))
KINDS = ("convex", "L", "T", "notch", "cylinder", "ellipse")


@pytest.fixture(scope="module")
def robot():
    r = SimRealRobot()
    yield r
    r.close()


# --- test objects ---------------------------------------------------------------------------------
def _box(x0: float, x1: float, y0: float, y1: float) -> tuple:
    return ((x0, y0), (x1, y0), (x1, y1), (x0, y1))


def _ccw(poly: np.ndarray) -> np.ndarray:
    x, y = poly[:, 0], poly[:, 1]
    return poly if np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)) > 0 else poly[::-1]


def _ngon(a: float, b: float, sides: int = 24) -> list:
    t = 2 * math.pi * np.arange(sides) / sides
    return [np.column_stack([a * np.cos(t), b * np.sin(t)])]


def _convex(rng: np.random.Generator) -> list:
    """A random convex polygon of 4-8 vertices, 4-8 cm across."""
    n, size = int(rng.integers(4, 9)), rng.uniform(0.04, 0.08)
    while True:
        a = np.sort(rng.uniform(0, 2 * math.pi, n))
        if np.diff(np.r_[a, a[0] + 2 * math.pi]).max() < 0.8 * math.pi:  # no sliver
            break
    r = size / 2 * rng.uniform(0.8, 1.0, n)
    pts = np.column_stack([r * np.cos(a), r * np.sin(a)]).astype(np.float32)
    return [_ccw(cv2.convexHull(pts)[:, 0, :].astype(float))]


def _bar(rng: np.random.Generator, kind: str) -> list:
    """An L, a T or a notched bar: a 6-9 x 2-3 cm bar with rectangles on one side."""
    length, width = rng.uniform(0.06, 0.09), rng.uniform(0.02, 0.03)
    arm, arm_w = rng.uniform(0.02, 0.035), rng.uniform(0.018, 0.028)
    base = _box(-length / 2, length / 2, 0, width)
    if kind == "L":
        return [base, _box(-length / 2, -length / 2 + arm_w, width, width + arm)]
    if kind == "T":
        return [base, _box(-arm_w / 2, arm_w / 2, width, width + arm)]
    notch, depth = rng.uniform(0.015, 0.03), rng.uniform(0.012, 0.02)
    top = width + depth
    return [base, _box(-length / 2, -notch / 2, width, top), _box(notch / 2, length / 2, width, top)]


def _novel(rng: np.random.Generator, kind: str, name: str) -> BlockShape:
    """An object of ``kind`` (``KINDS``), 3-6 cm tall, origin at its bounding-box centre."""
    if kind == "convex":
        parts = _convex(rng)
    elif kind == "cylinder":
        parts = _ngon(*[rng.uniform(0.015, 0.03)] * 2)
    elif kind == "ellipse":
        parts = _ngon(rng.uniform(0.022, 0.035), rng.uniform(0.013, 0.02))
    else:
        parts = _bar(rng, kind)
    return _centred(name, parts, rng.uniform(0.03, 0.06))


def _centred(name: str, parts: list, height: float) -> BlockShape:
    """``custom_shape`` with the origin moved to the bounding-box centre."""
    pts = np.concatenate([np.asarray(p, float) for p in parts])
    mid = (pts.min(0) + pts.max(0)) / 2
    return custom_shape(name, [np.asarray(p, float) - mid for p in parts], height)


def _packed(rng: np.random.Generator, shapes: list[BlockShape], per_row: int = 3, gap: float = 0.0015) -> Case:
    """``shapes`` in rows around (0.5, 0), bounding boxes ``gap`` apart (random yaw; several-part
    objects at a multiple of 90 deg, so that bars lie flush against their neighbours), each its own
    colour. A library shape keeps its name and no custom geometry."""
    placed = []
    for s in shapes:
        yaw = rng.uniform(-math.pi, math.pi) if len(s.parts) == 1 else float(rng.integers(4)) * math.pi / 2
        c, si = math.cos(yaw), math.sin(yaw)
        pts = np.concatenate([np.asarray(p) for p in s.parts]) @ np.array([[c, -si], [si, c]]).T
        placed.append((s, yaw, pts.min(0), pts.max(0)))
    layout, x = [], 0.0
    for i in range(0, len(placed), per_row):
        row = placed[i:i + per_row]
        depth = max(hi[0] - lo[0] for _, _, lo, hi in row)
        width = sum(hi[1] - lo[1] for _, _, lo, hi in row) + gap * (len(row) - 1)
        y = -width / 2
        for s, yaw, lo, hi in row:
            layout.append((s, yaw, x + depth / 2 - (lo[0] + hi[0]) / 2, y - lo[1]))
            y += hi[1] - lo[1] + gap
        x += depth + gap
    objs = [CaseObject(s.name, RGB[k], (0.5 + px - (x - gap) / 2, py, s.height / 2 + 0.001), (0, 0, yaw),
                       None if SHAPES.get(s.name) == s else s)
            for k, (s, yaw, px, py) in enumerate(layout)]
    return Case(tuple(objs), "packed")


# --- scoring ----------------------------------------------------------------------------------------
def _score(robot: SimRealRobot, found: list) -> list[dict]:
    """Per true object: the reconstruction of its colour that overlaps it most, IoU, height error
    (mm), centroid error (mm), parts (a missed object scores IoU 0 and infinite errors)."""
    rows = []
    for t in robot.hidden_truth():
        true = getattr(t, "geometry", None) or robot._world.blocks[t.index].shape  # scoring only
        pose = (t.x, t.y, t.yaw)
        mine = [d for d in found if tuple(d.rgb) == tuple(t.rgb)]
        ious = [footprint_iou(d.block, (d.x, d.y, d.yaw), true, pose) for d in mine]
        if not mine:
            rows.append(dict(index=t.index, iou=0.0, height_mm=math.inf, pose_mm=math.inf, parts=0, n=0))
            continue
        d = mine[int(np.argmax(ious))]
        rows.append(dict(index=t.index, iou=max(ious), height_mm=1000 * abs(d.block.height - true.height),
                         pose_mm=1000 * pose_error(d.block, (d.x, d.y, d.yaw), true, pose),
                         parts=len(d.block.parts), n=len(mine), det=d))
    return rows


def _medians(rows: list[dict]) -> tuple[float, float, float]:
    return tuple(float(np.median([r[k] for r in rows])) for k in ("iou", "height_mm", "pose_mm"))


def _convex_ccw(part) -> bool:
    q = np.asarray(part)
    e = np.roll(q, -1, axis=0) - q
    cross = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    return bool((cross >= -1e-12).all())


def _check_block(block: BlockShape) -> None:
    """Convex CCW parts of 3-16 vertices whose union is one footprint, overlapping little."""
    assert 1 <= len(block.parts) <= 3
    for part in block.parts:
        assert 3 <= len(part) <= 16 and _convex_ccw(part), part
    if len(block.parts) > 1:
        assert block.outline is not None  # custom_shape traced the union: the parts touch
        # each part lies in the union, so its IoU with it is its share of the union's area: the shares
        # add up to 1 when the parts do not overlap
        shares = sum(footprint_iou(BlockShape("p", (p,)), (0, 0, 0), block, (0, 0, 0)) for p in block.parts)
        assert abs(shares - 1) < 0.03


# --- tests ------------------------------------------------------------------------------------------
def test_scoring_helpers():
    cube = SHAPES["cube"]
    assert footprint_iou(cube, (0.5, 0.0, 0.0), cube, (0.5, 0.0, math.pi / 2)) == pytest.approx(1.0, abs=0.01)
    assert footprint_iou(cube, (0.5, 0.0, 0.0), cube, (0.51, 0.0, 0.0)) == pytest.approx(35 / 55, abs=0.01)
    assert footprint_iou(cube, (0.5, 0.0, 0.0), cube, (0.6, 0.0, 0.0)) == 0.0
    assert pose_error(cube, (0.5, 0.0, 0.0), cube, (0.503, -0.004, 1.0)) == pytest.approx(0.005, abs=3e-4)
    # the centroids, not the origins: a half disc's lies 4 r / (3 pi) from its flat side, r / 2 from its
    # bounding-box centre (its origin), so turning it about its origin moves its centroid
    half, r = SHAPES["half-cylinder"], 0.0225
    assert pose_error(half, (0.5, 0.0, 0.0), half, (0.5, 0.0, math.pi)) == pytest.approx(
        2 * (r / 2 - 4 * r / (3 * math.pi)), abs=2e-4)


def test_convex_and_non_convex_objects_are_rebuilt(robot):
    rng = np.random.default_rng(21)
    shapes = [_centred("convex", _convex(rng), 0.05), _centred("ell", _bar(rng, "L"), 0.035),
              _centred("notched", _bar(rng, "notch"), 0.045)]
    objs = [CaseObject(s.name, RGB[k + 1], (0.5, 0.11 * (k - 1), s.height / 2 + 0.001), (0, 0, 0.4 * k), s)
            for k, s in enumerate(shapes)]
    robot.reset(Case(tuple(objs)), 2)
    found = reconstruct(robot.observe())
    assert len(found) == 3 and all(isinstance(d, Detection) and d.yaw == 0.0 for d in found)
    rows = sorted(_score(robot, found), key=lambda r: r["index"])
    for r, want_parts in zip(rows, ((1, 1), (2, 3), (2, 3)), strict=True):
        assert r["n"] == 1 and r["iou"] >= 0.85 and r["height_mm"] <= 3.0 and r["pose_mm"] <= 5.0, r
        assert want_parts[0] <= r["parts"] <= want_parts[1], r
        _check_block(r["det"].block)


def test_tightly_packed_novel_objects_meet_the_targets(robot):
    rows = []
    for seed in (7, 8):
        rng = np.random.default_rng(seed)
        shapes = [_novel(rng, kind, f"novel-{seed}-{i}") for i, kind in enumerate(rng.permutation(KINDS))]
        robot.reset(_packed(rng, shapes), seed)
        frame = robot.observe()
        found = ReconstructionConfig().detect(frame)
        assert [d.shape for d in found] == [f"rec-{i}" for i in range(len(found))]
        assert [PALETTE.index(tuple(d.rgb)) for d in found] == sorted(PALETTE.index(tuple(d.rgb)) for d in found)
        assert sum(d.is_target for d in found) == 1 and found[0].rgb == TARGET_RGB
        scene = _score(robot, found)
        assert len(scene) == 6 and all(r["n"] == 1 for r in scene)  # one object per colour, none split
        for r in scene:
            _check_block(r["det"].block)
            assert r["iou"] >= 0.7, r
        rows += scene
    iou, height, pose = _medians(rows)
    print(f"packed novel objects: IoU {iou:.3f}, height {height:.2f} mm, pose {pose:.2f} mm")
    assert iou >= 0.85 and height <= 3.0 and pose <= 5.0


def test_levelling_takes_out_a_tilted_calibration():
    exact = SimRealRobot(perturbation=Perturbation.none())
    try:
        shape = _centred("hexagon", _ngon(0.025, 0.025, 6), 0.04)
        exact.reset(Case((CaseObject("hexagon", RGB[0], (0.56, 0.08, 0.021), (0, 0, 0.3), shape),)), 0)
        frame = exact.observe()
    finally:
        exact.close()
    turn = cv2.Rodrigues(np.radians([0.3, -0.2, 0.0]))[0]  # the calibration believes a tilted camera
    pose = frame.world_from_camera.copy()
    pose[:3, :3] = turn @ pose[:3, :3]
    tilted = dataclasses.replace(frame, world_from_camera=pose)
    (ref,) = reconstruct(frame)
    (level,) = reconstruct(tilted)
    (raw,) = ReconstructionConfig(level=False).detect(tilted)
    assert ref.block.height == pytest.approx(0.04, abs=0.0015)
    assert math.hypot(level.x - ref.x, level.y - ref.y) < 0.0005
    assert abs(level.block.height - ref.block.height) < 0.0005
    assert math.hypot(raw.x - ref.x, raw.y - ref.y) > 0.003  # 0.36 deg at 0.66 m: 4 mm


def test_library_shapes_are_rebuilt(robot):
    rng = np.random.default_rng(5)
    robot.reset(_packed(rng, [SHAPES[n] for n in rng.permutation(GENERATED_SHAPES)]), 5)
    rows = _score(robot, reconstruct(robot.observe()))
    names = {t.index: t.shape for t in robot.hidden_truth()}
    by_shape = {names[r["index"]]: r for r in rows}
    iou, height, pose = _medians(rows)
    assert iou >= 0.85 and height <= 3.0 and pose <= 3.0, (iou, height, pose)
    assert min(r["iou"] for r in rows) >= 0.8
    assert by_shape["concave"]["parts"] >= 2
    assert all(by_shape[s]["parts"] == 1 for s in ("cube", "rect", "half-cube", "triangle", "cylinder"))


def test_one_colour_at_two_heights_comes_apart_at_one_height_not(robot):
    low, high = (custom_shape(n, [_box(-0.02, 0.02, -0.02, 0.02)], h) for n, h in (("low", 0.03), ("high", 0.05)))
    robot.reset(Case((CaseObject("low", RGB[2], (0.5, -0.0202, 0.016), (0, 0, 0), low),
                      CaseObject("high", RGB[2], (0.5, 0.0202, 0.026), (0, 0, 0), high))), 1)
    found = reconstruct(robot.observe())
    assert len(found) == 2 and found[0].rgb == found[1].rgb == PALETTE[2]
    rows = sorted(_score(robot, found), key=lambda r: r["index"])
    assert [round(r["det"].block.height, 2) for r in rows] == [0.03, 0.05]
    assert all(r["iou"] >= 0.85 for r in rows), rows
    # flush at one height they are one region, one object: their union (the simulator's collision
    # margins hold them ~1.5 mm apart, under a heightmap cell)
    exact = SimRealRobot(perturbation=Perturbation.none())
    try:
        exact.reset(Case((CaseObject("low", RGB[2], (0.5, -0.02, 0.016), (0, 0, 0), low),
                          CaseObject("low", RGB[2], (0.5, 0.02, 0.016), (0, 0, 0), low))), 0)
        (one,) = reconstruct(exact.observe())
        truth = exact.hidden_truth()
    finally:
        exact.close()
    pair = BlockShape("pair", tuple(tuple((x + t.x, y + t.y) for x, y in low.parts[0]) for t in truth), 0.03)
    assert footprint_iou(one.block, (one.x, one.y, 0.0), pair, (0.0, 0.0, 0.0)) >= 0.9
    assert len(one.block.parts) == 1 and one.fit > 0.95  # a rectangle: convex


def test_reconstructed_objects_load_and_settle(robot):
    rng = np.random.default_rng(9)
    shapes = [_novel(rng, kind, f"n{i}") for i, kind in enumerate(KINDS)]
    robot.reset(_packed(rng, shapes), 9)
    found = reconstruct(robot.observe())
    assert len(found) == 6
    case = Case(tuple(CaseObject(d.shape, tuple(c / 255 for c in d.rgb), (d.x, d.y, d.block.height / 2 + 0.001),
                                 (0.0, 0.0, d.yaw), d.block) for d in found), "rebuilt")
    with World() as world:
        world.load(case)
        world.settle()
        assert not world.blown_up() and not world.outside()
        pos = world.positions()
        placed = np.array([o.position for o in case.objects])
        assert np.abs(pos[:, :2] - placed[:, :2]).max() < 0.005  # neighbours overlapping a little push apart
        assert np.abs(pos[:, 2] - placed[:, 2]).max() < 0.003  # standing upright on the table


def test_a_push_in_the_reconstructed_belief_moves_objects_as_in_reality():
    """A two-object scene (an L bar pushed into a 16-gon disc): the same 10 cm push in the belief world
    built from the reconstruction (``perception.to_case``) and in the reality it was seen in move both
    objects alike: each ends within 6 mm of where it truly went, and the disc, pushed by the bar, moves
    at least 2 cm in both worlds (the contact happens in the belief too)."""
    ell = custom_shape("ell", [_box(-0.04, 0.04, -0.02, 0.0), _box(-0.04, -0.015, 0.0, 0.025)], 0.05)
    disc = custom_shape("disc", [np.column_stack([0.025 * np.cos(t), 0.025 * np.sin(t)])
                                 for t in [2 * math.pi * np.arange(16) / 16]], 0.04)
    case = Case((CaseObject("ell", RGB[0], (0.47, 0.0, 0.026), (0, 0, 0), ell),
                 CaseObject("disc", RGB[3], (0.55, 0.0, 0.021), (0, 0, 0), disc)), name="push-pair")
    start, end = (0.40, -0.005), (0.50, -0.005)  # along +x into the bar's back, then the disc
    with SimRealRobot(perturbation=Perturbation.none()) as reality, World() as belief:
        reality.reset(case, 0)
        seen = reconstruct(reality.observe())
        assert len(seen) == 2
        belief.load(to_case(seen, "belief"))
        before = belief.positions()[:, :2].copy()
        assert reality.push(start, end).executed and belief.push(start, end).valid
        # where each object's footprint centroid ended (a reconstruction's origin is its centroid)
        truth = {tuple(t.rgb): centroid(parts_at(t.geometry, t.x, t.y, t.yaw)) for t in reality.hidden_truth()}
        after = belief.positions()[:, :2]
        for k, block in enumerate(belief.blocks):
            assert np.linalg.norm(after[k] - truth[tuple(block.rgb)]) < 0.006, (block.rgb, after[k], truth)
        moved = np.linalg.norm(after - before, axis=1)
        assert moved.min() > 0.02, moved


def test_a_target_the_library_cannot_see_is_an_unsolved_trial_the_reconstruction_plays(tmp_path):
    """A 3 cm tall blue prism: below the library perception's top height (tuned for 4.5 cm blocks), so
    with ``perception=library`` no target is seen and the trial ends at once, unsolved, reason
    ``target_unseen`` (no crash, no action); the reconstruction sees it and plays; planning on the
    truth (``TrueShapes``) too, its perception rows scoring IoU 1 and no height error."""
    from more.evaluation.episode import TrialSetup  # noqa: PLC0415
    from more.evaluation.trials import RunLog, TrialPlan  # noqa: PLC0415
    from more.planning.planners import TreePlanner  # noqa: PLC0415
    from more.robot.evaluation import evaluate_robot  # noqa: PLC0415
    from more.robot.perception import PerceptionConfig  # noqa: PLC0415
    from more.robot.scene import TrueShapes  # noqa: PLC0415
    from more.search import SearchConfig  # noqa: PLC0415
    from more.world.analytic_grasp import AnalyticGrasp  # noqa: PLC0415
    from more.world.config import SimConfig  # noqa: PLC0415

    low = custom_shape("low", [_box(-0.025, 0.025, -0.02, 0.02)], 0.03)
    case = Case((CaseObject("low", RGB[0], (0.5, 0.0, 0.016), (0, 0, 0.3), low),
                 CaseObject("cube", RGB[2], (0.56, 0.06, 0.0235), (0, 0, 0))), name="low-target")
    setup = TrialSetup(TreePlanner(budget=2, search=SearchConfig(budget=2)), SimConfig(), AnalyticGrasp())
    with SimRealRobot() as robot:
        played = {}
        for name, perception in (("library", PerceptionConfig()), ("reconstruct", ReconstructionConfig()),
                                 ("truth", TrueShapes())):
            played[name] = evaluate_robot([case], setup, robot, TrialPlan(1, 0, "none"), RunLog(tmp_path / name),
                                          perception).iloc[0]
    assert (played["library"]["reason"], played["library"]["num_actions"]) == ("target_unseen", 0)
    assert played["library"]["completed"] == 0
    for name in ("reconstruct", "truth"):
        assert played[name]["reason"] != "target_unseen" and played[name]["num_actions"] >= 1, played[name]
    rows = pd.read_csv(tmp_path / "truth" / "perception.csv")
    assert (rows["iou"] > 0.999).all() and (rows["height_error_mm"] < 1e-6).all()
